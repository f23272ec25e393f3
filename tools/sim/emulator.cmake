# The LMS200 emulator part of avc-sim (`avc-sim emulate`), also linked by the serial tests to
# run the emulator in-process. docs/serial.md, "The emulator".
add_library(avc_sim_emulator STATIC
  emulator/lms200_emulator.cpp
  emulator/emulator_pty.cpp
  emulator/emulator_output.cpp
  emulator/emulator_scans.cpp
  emulator/emulator_commands.cpp
  emulator/fault_spec.cpp
  emulator/scan_source.cpp
  emulator/emulate.cpp)
target_include_directories(avc_sim_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/emulator ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(avc_sim_emulator PUBLIC avc::lms200 avc::rec avc::hal avc::hal_recording util)
avc_set_target_defaults(avc_sim_emulator)
target_link_libraries(avc_sim_parts INTERFACE avc_sim_emulator)
