# Fleet (docs/fleet.md): the uplink's parts (any target), and the uplink + avc-collect with a
# real mosquitto broker on 127.0.0.1 (host only: /usr/sbin/mosquitto, the avcd program).
avc_add_test(fleet_unit_test
  SOURCES fleet/fleet_unit_test.cpp
  DEPS avcd_app
  LABELS fleet
  TIMEOUT 60)

if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-collect AND TARGET avc-sim)
  # The feeder: synthetic events through the real event log and uplink (tests, tools/bench_fleet.sh).
  add_executable(uplink_feeder fleet/uplink_feeder.cpp)
  target_link_libraries(uplink_feeder PRIVATE avcd_app)
  avc_set_target_defaults(uplink_feeder)

  avc_add_test(fleet_test
    SOURCES fleet/fleet_test.cpp
    DEPS avcd_app avcd_uplink avc::model avc::bow avc_collect_store
    LABELS "fleet;e2e"
    TIMEOUT 300)
  target_include_directories(fleet_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/avcd ${CMAKE_CURRENT_SOURCE_DIR}/fleet)
  add_dependencies(fleet_test uplink_feeder avc-collect avcd avc-sim)
  # One ctest entry per group, so that ctest -j runs them side by side (about 30 s each at most).
  set_tests_properties(fleet_test PROPERTIES ENVIRONMENT "GTEST_FILTER=FleetStream.*")
  add_test(NAME fleet_outage_test COMMAND fleet_test --gtest_filter=FleetOutage.*)
  add_test(NAME fleet_restart_test COMMAND fleet_test --gtest_filter=FleetRestart.*)
  add_test(NAME fleet_bad_input_test COMMAND fleet_test --gtest_filter=FleetBadInput.*)
  add_test(NAME fleet_replay_test COMMAND fleet_test --gtest_filter=FleetReplay.*)
  add_test(NAME fleet_avcd_kill_test COMMAND fleet_test --gtest_filter=FleetAvcdKill.*)
  set_tests_properties(fleet_outage_test fleet_restart_test fleet_bad_input_test fleet_replay_test fleet_avcd_kill_test PROPERTIES
    TIMEOUT 300 LABELS "fleet;e2e" SKIP_RETURN_CODE 77)
endif()
