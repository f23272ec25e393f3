# Laser front end: calibration, geometry, registration, road removal, segmentation, measurements,
# memory (docs/cloud.md). Portable: these also run on the aarch64 build under qemu.
avc_add_test(cloud_geometry_test SOURCES cloud/geometry_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_registration_test SOURCES cloud/registration_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_road_test SOURCES cloud/road_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_segmentation_test SOURCES cloud/segmentation_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_front_end_test SOURCES cloud/front_end_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_pass_answer_test SOURCES cloud/pass_answer_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_static_scene_test SOURCES cloud/static_scene_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_far_side_test SOURCES cloud/far_side_test.cpp DEPS avc::cloud LABELS cloud camera)
avc_add_test(cloud_axle_test SOURCES cloud/axle_test.cpp cloud/axle_causes_test.cpp DEPS avc::cloud LABELS cloud)
avc_add_test(cloud_weather_repair_test SOURCES cloud/weather_repair_test.cpp DEPS avc::cloud LABELS cloud)
# Buffers reserved for the worst case are resident only once written (docs/avcd.md "Memory budget").
avc_add_test(cloud_memory_test SOURCES cloud/memory_test.cpp DEPS avc::cloud avc::features LABELS cloud)

if(NOT CMAKE_CROSSCOMPILING)
  # The `avc-features cloud` subcommand (tools/features/cmd_cloud.cpp) in a stand-alone driver,
  # and its end-to-end test on a session directory made from synthetic scans.
  add_executable(avc-features-cloud-dev cloud/cloud_tool_main.cpp ${PROJECT_SOURCE_DIR}/tools/features/cmd_cloud.cpp)
  target_link_libraries(avc-features-cloud-dev PRIVATE avc::cloud avc::pcd avc::hal_recording avc::hal_session)
  avc_set_target_defaults(avc-features-cloud-dev)
  avc_add_test(cloud_tool_test SOURCES cloud/tool_test.cpp DEPS avc::cloud avc::pcd avc::rec LABELS cloud)
  add_dependencies(cloud_tool_test avc-features-cloud-dev)
endif()

if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-sim)
  # The front end on `avc-sim session` traffic: vehicle count and lengths against truth.json,
  # no allocation per scan (needs the tools: AVC_BUILD_TOOLS=ON).
  avc_add_test(cloud_sim_session_test SOURCES cloud/sim_session_test.cpp
               DEPS avc::cloud avc::hal_recording LABELS cloud TIMEOUT 600)
  add_dependencies(cloud_sim_session_test avc-sim)
endif()

if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-sim)
  # The lane's hard cases: weather, a blocked screen, lane changes, long stops, reversing,
  # pedestrians beside a vehicle (tests/cloud/hard_cases_test.cpp, docs/cloud.md).
  avc_add_test(cloud_hard_cases_test SOURCES cloud/hard_cases_test.cpp
               DEPS avc::cloud avc::hal_recording LABELS cloud TIMEOUT 600)
  add_dependencies(cloud_hard_cases_test avc-sim)
  # Three ctest entries over the one executable (ctest -j runs them side by side).
  set_tests_properties(cloud_hard_cases_test PROPERTIES ENVIRONMENT "GTEST_FILTER=HardCases.Rain*:HardCases.Snow*")
  add_test(NAME cloud_hard_screen_test COMMAND cloud_hard_cases_test --gtest_filter=HardCases.Blocked*:HardCases.LaneChange*)
  add_test(NAME cloud_hard_vehicles_test COMMAND cloud_hard_cases_test
           --gtest_filter=HardCases.Vehicle*:HardCases.Pedestrian*:HardCases.Reversing*)
  set_tests_properties(cloud_hard_screen_test cloud_hard_vehicles_test PROPERTIES TIMEOUT 600 LABELS cloud)
endif()
