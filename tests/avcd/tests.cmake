# avcd: queues, events, config, event log durability, the program end to end.
# Until tools/avcd/CMakeLists.txt includes app.cmake, pull it in here.
if(NOT TARGET avcd_app)
  include(${PROJECT_SOURCE_DIR}/tools/avcd/app.cmake)
endif()

avc_add_test(avcd_pipeline_test
  SOURCES avcd/spsc_queue_test.cpp avcd/event_test.cpp
  DEPS avcd_app_base
  TIMEOUT 120)

avc_add_test(avcd_config_test
  SOURCES avcd/config_test.cpp avcd/json_lite_test.cpp avcd/session_loader_test.cpp avcd/link_budget_test.cpp
  DEPS avcd_app
  TIMEOUT 60)

# Event log (durability, kill -9), sd_notify, stop signals, status line.
avc_add_test(avcd_event_log_test
  SOURCES avcd/event_log_test.cpp avcd/event_log_group_test.cpp avcd/daemon_test.cpp
  DEPS avcd_app_base avc::pipeline
  TIMEOUT 300)

# End to end on a simulated session (host only: it runs avc-sim and the avcd program).
if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-sim)
  avc_add_test(avcd_replay_test
    SOURCES avcd/replay_test.cpp avcd/reject_test.cpp avcd/discard_test.cpp avcd/worst_case_test.cpp
    DEPS avcd_app avc::model avc::bow
    LABELS e2e
    TIMEOUT 1500)
  target_include_directories(avcd_replay_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/avcd)
  add_dependencies(avcd_replay_test avc-sim avcd)
  # Three ctest entries over the one executable, so that ctest -j runs them side by side:
  # the replay itself, the durability tests (kill -9, SIGTERM), the camera path and live mode.
  set_tests_properties(avcd_replay_test PROPERTIES
    ENVIRONMENT "GTEST_FILTER=AvcdReplay.InProcessEvents*:AvcdReplay.Program*:AvcdReplay.Refuses*:AvcdReplay.BadConfig*")
  add_test(NAME avcd_replay_durability_test COMMAND avcd_replay_test
           --gtest_filter=AvcdReplay.Kill*:AvcdReplay.Sigterm*)
  add_test(NAME avcd_camera_live_test COMMAND avcd_replay_test
           --gtest_filter=AvcdReplay.InProcessCamera*:AvcdLive.*)
  # The reject option (model.min_confidence, best_guess, GPIO code 0), tests/avcd/reject_test.cpp.
  add_test(NAME avcd_reject_test COMMAND avcd_replay_test --gtest_filter=AvcdReject.*)
  # Objects the front end drops when they end are logged and counted (tests/avcd/discard_test.cpp).
  add_test(NAME avcd_discard_test COMMAND avcd_replay_test --gtest_filter=AvcdDiscard.*)
  # The worst case the buffers are sized from: a 13.35 m bus at walking pace (tests/avcd/worst_case_test.cpp).
  add_test(NAME avcd_worst_case_test COMMAND avcd_replay_test --gtest_filter=AvcdWorstCase.*)
  set_tests_properties(avcd_replay_durability_test avcd_camera_live_test avcd_reject_test avcd_discard_test
                       avcd_worst_case_test PROPERTIES
    TIMEOUT 1500 LABELS "e2e" SKIP_RETURN_CODE 77)
endif()

# The clean-room generator's session through the real avcd program (tools/indep_gen/README.md).
if(NOT CMAKE_CROSSCOMPILING AND TARGET avcd)
  add_test(NAME avcd_indep_gen_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/avcd/indep_gen_test.sh $<TARGET_FILE:avcd> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/indep_gen_test)
  set_tests_properties(avcd_indep_gen_test PROPERTIES TIMEOUT 300 LABELS "e2e")
endif()

# The .deb (cmake/Packaging.cmake): built with CPack from this tree and checked with dpkg-deb.
if(TARGET avcd)
  add_test(NAME avcd_package_test
           COMMAND ${PROJECT_SOURCE_DIR}/tools/avcd/dist/check_package.sh
                   ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_SYSTEM_PROCESSOR})
  set_tests_properties(avcd_package_test PROPERTIES TIMEOUT 120 LABELS package)
endif()

# [record]: the session recorder alone (rotation, disk bound, full queues, errors, frames).
avc_add_test(avcd_recorder_test
  SOURCES avcd/session_recorder_test.cpp
  DEPS avcd_app
  TIMEOUT 120)
# [record] end to end: avcd run live against the emulator, the session replayed by avcd replay.
if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-sim)
  avc_add_test(avcd_record_e2e_test
    SOURCES avcd/record_e2e_test.cpp
    DEPS avcd_app avc::model avc::bow
    LABELS e2e pty
    TIMEOUT 300)
  target_include_directories(avcd_record_e2e_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/avcd)
  add_dependencies(avcd_record_e2e_test avc-sim avcd)
  set_tests_properties(avcd_record_e2e_test PROPERTIES PROCESSORS 2 RESOURCE_LOCK lms200_pty
    ENVIRONMENT "GTEST_FILTER=AvcdRecord.*:-AvcdRecord.Frames*")
  # record.frames with the camera from a .avcf file (camera.device = replay:FILE): about 40 s.
  add_test(NAME avcd_record_frames_e2e_test COMMAND avcd_record_e2e_test --gtest_filter=AvcdRecord.Frames*)
  set_tests_properties(avcd_record_frames_e2e_test PROPERTIES
    TIMEOUT 300 LABELS "e2e;pty" PROCESSORS 2 RESOURCE_LOCK lms200_pty)
endif()

# Toll schemes (docs/toll.md): parser, rules, the shipped tables, the loader's file:line errors.
avc_add_test(avcd_toll_test SOURCES avcd/toll_test.cpp DEPS avcd_app TIMEOUT 60)
# Start-up page release (tools/avcd/app/memory_trim.hpp).
avc_add_test(avcd_memory_trim_test SOURCES avcd/memory_trim_test.cpp DEPS avcd_app TIMEOUT 60)
target_compile_definitions(avcd_toll_test PRIVATE AVC_TOLL_DIR="${PROJECT_SOURCE_DIR}/tools/avcd/dist/toll")
