// Text files of tests/data/features (written by avc-features-golden on the host with PCL,
// read by the portable golden test, also under qemu on aarch64). Numbers are %.9g, "nan" for NaN;
// lines starting with '#' are comments.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace avc::test::golden {

/// All numbers of the non-comment lines, one vector per line.
inline std::vector<std::vector<double>> read_rows(const std::string& path, bool* ok = nullptr) {
  std::ifstream f(path);
  if (ok) *ok = static_cast<bool>(f);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::vector<double> r;
    std::string tok;
    while (is >> tok) r.push_back(tok == "nan" || tok == "-nan" ? NAN : std::strtod(tok.c_str(), nullptr));
    rows.push_back(std::move(r));
  }
  return rows;
}

inline void write_value(std::FILE* f, double v) {
  if (std::isnan(v)) {
    std::fputs("nan", f);
  } else if (v == 0.0) {
    std::fputs(std::signbit(v) ? "-0" : "0", f);
  } else {
    std::fprintf(f, "%.9g", v);
  }
}

}  // namespace avc::test::golden
