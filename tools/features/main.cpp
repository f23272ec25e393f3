// avc-features: descriptor inspection. Prints normals, FPFH or VFH of a cloud at full float
// precision (one result per line), so that they can be diffed against PCL's output; and exports
// segmented vehicle clouds from a session (cloud). docs/features.md "Inspection tool".
#include <cstdio>
#include <cstring>

#include "commands.hpp"

namespace {
void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: avc-features <command> [options]\n"
               "  normals --in FILE [--normal-radius R] [--indices FILE] [--viewpoint x,y,z] ...\n"
               "  fpfh    --in FILE [--radius R] [--normal-radius R] [--indices FILE | --voxel LEAF] ...\n"
               "  vfh     --in FILE [--normal-radius R] [--indices FILE] [--viewpoint x,y,z] ...\n"
               "  cloud   SESSION_DIR --vehicle N --out FILE.pcd   export a segmented vehicle cloud\n"
               "run 'avc-features <command> --help' for all options of a command\n");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const char* cmd = argv[1];
  if (!std::strcmp(cmd, "normals") || !std::strcmp(cmd, "fpfh") || !std::strcmp(cmd, "vfh"))
    return descriptors_main(argc - 1, argv + 1);
  if (!std::strcmp(cmd, "cloud")) return cloud_main(argc - 1, argv + 1);
  std::fprintf(stderr, "avc-features: unknown command '%s'\n", cmd);
  usage(stderr);
  return 2;
}
