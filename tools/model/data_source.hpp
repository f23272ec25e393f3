// The --data options shared by avc-model (build, verify) and avc-eval: several --data
// directories (simulator datasets, recorded sessions, exported clouds, PCD clouds; dataset.hpp),
// --speed for recorded sessions, the t_unix_s matching tolerance, and the cloud source and
// front-end configuration they imply.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "compiler.hpp"

namespace avc::tools {

struct DataArgs {
  std::vector<std::string> dirs;
  DataOptions opt;
  std::string dump_clouds;  ///< --dump-clouds DIR: every vehicle's cloud as binary PCD + clouds.csv
};

/// Takes --data DIR, --speed camera|truth|config, --label-tolerance-s T, --dump-clouds DIR.
/// @return true if `flag` was one of them; a bad value sets *err.
bool data_flag(const std::string& flag, const std::function<std::string()>& value, DataArgs* d, std::string* err);

extern const char* const kDataUsage;  ///< the options' help lines

/// Reads every directory; picks the cloud source (unless given) and the front-end configuration
/// of the sessions (they must all bind the same parameters). @return "" or the error.
std::string resolve_data(const DataArgs& d, bool source_given, CloudSource* source, Dataset* ds,
                         cloud::FrontEndConfig* fe);

/// --dump-clouds: each entry's cloud (as training sees it) as DIR/<name>.pcd (binary; '/' in
/// names becomes '_') and a row of DIR/clouds.csv "name,class,points,pcd". @return "" or the error.
std::string dump_clouds(const Dataset& ds, CloudSource source, const std::string& dir);

}  // namespace avc::tools
