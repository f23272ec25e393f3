#pragma once
// Whole-file read and write for the avcd tests: std only, so a test target that links none of the
// model or front-end code (the event-log tests) can share it with test_support.hpp.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace avcd_test {

/// The file's bytes; empty when it cannot be opened (the test's own assertions then fail).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Replaces the file's contents with `s`.
inline void write_file(const std::filesystem::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

}  // namespace avcd_test
