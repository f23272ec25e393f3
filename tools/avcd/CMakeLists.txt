# avcd, the device program (built for every target, host and aarch64). Subcommands, one file
# each: record (live capture through the LMS200 driver), decode (recordings and telegram
# streams to JSON). No nlohmann-json here: JSON is written by hand.
add_executable(avcd
  main.cpp
  cmd_record.cpp
  cmd_decode.cpp)
target_link_libraries(avcd PRIVATE avc::lms200 avc::rec avc::hal_serial avc::hal_lms200 avc::hal_recording)
avc_set_target_defaults(avcd)

# run / replay / info: tools/avcd/app (app.cmake); main.cpp dispatches to them.
include(app.cmake)
target_link_libraries(avcd PRIVATE avcd_app)
target_compile_definitions(avcd PRIVATE AVCD_HAVE_APP=1)
