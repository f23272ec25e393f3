// Weak default for `avc-features cloud`; the real command (cmd_cloud.cpp, the cloud front end's
// part) overrides it at link time when it is built.
#include <cstdio>

#include "commands.hpp"

__attribute__((weak)) int cloud_main(int /*argc*/, char** /*argv*/) {
  std::fprintf(stderr, "avc-features cloud: not built (needs tools/features/cmd_cloud.cpp and avc::cloud)\n");
  return 1;
}
