// Subcommands of avc-features. argv[0] is the subcommand name; each returns the exit code
// (0 ok, 1 input or processing error, 2 bad usage).
#pragma once

/// normals | fpfh | vfh (cmd_descriptors.cpp).
int descriptors_main(int argc, char** argv);
/// cloud: export a segmented vehicle from a session directory. Defined by the cloud front end's
/// cmd_cloud.cpp when it is built; otherwise the weak stub in cmd_cloud_stub.cpp says so.
int cloud_main(int argc, char** argv);
