// avcd's run, replay and info commands (docs/avcd.md). The program's main (tools/avcd/main.cpp)
// dispatches `avcd run ...` to avcd_run_main(argc - 1, argv + 1) and so on: argv[0] is the
// command name ("run"), argv[1..] its arguments. Each returns the process exit code:
// 0 success, 1 runtime failure, 2 usage or configuration error (message on stderr).
#pragma once

int avcd_run_main(int argc, char** argv);
int avcd_replay_main(int argc, char** argv);
int avcd_info_main(int argc, char** argv);
