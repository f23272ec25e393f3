# Camera HAL, GPIO, speed (Kalman, accumulated mean, camera SpeedSource) and the vision
# estimator (docs/camera.md, docs/gpio.md). Portable tests also run on the aarch64 build under
# qemu; the CCTV clip and simulator-session tests need host data and tools (host only).
avc_add_test(camera_hal_test SOURCES camera/camera_hal_test.cpp DEPS avc::hal_camera avc::rec LABELS camera TIMEOUT 60)
avc_add_test(gpio_test SOURCES camera/gpio_test.cpp DEPS avc::hal_gpio LABELS camera TIMEOUT 60)
avc_add_test(speed_test SOURCES camera/speed_test.cpp DEPS avc::speed LABELS camera TIMEOUT 60)
avc_add_test(speed_stop_test SOURCES camera/speed_stop_test.cpp DEPS avc::speed LABELS camera TIMEOUT 60)
if(TARGET avc::vision)
  avc_add_test(vision_mask_test SOURCES camera/mask_test.cpp DEPS avc::vision LABELS camera TIMEOUT 120)
  avc_add_test(vision_gaussian_mixture_test SOURCES camera/gaussian_mixture_test.cpp DEPS avc::vision avc::opencv LABELS camera TIMEOUT 300)
  avc_add_test(vision_ghost_filter_test SOURCES camera/ghost_filter_test.cpp DEPS avc::vision LABELS camera TIMEOUT 60)
  avc_add_test(vision_lane_band_test SOURCES camera/lane_band_test.cpp DEPS avc::vision LABELS camera TIMEOUT 60)
  avc_add_test(vision_estimator_test
    SOURCES camera/estimator_test.cpp camera/aligned_alloc_counter.cpp
    DEPS avc::vision avc::speed avc::opencv LABELS camera TIMEOUT 600
    ARGS --gtest_filter=-*AccumulatedMeanRegisters*:*AllocationsPerFrame*)
  # The same executable, its two longest tests registered apart (ctest -j runs them in parallel;
  # under qemu each takes a minute or two).
  add_test(NAME vision_finding_test COMMAND vision_estimator_test --gtest_filter=*AccumulatedMeanRegisters*)
  add_test(NAME vision_alloc_test COMMAND vision_estimator_test --gtest_filter=*AllocationsPerFrame*)
  set_tests_properties(vision_finding_test vision_alloc_test PROPERTIES TIMEOUT 600 LABELS camera SKIP_RETURN_CODE 77)
endif()
if(TARGET avc::vision AND NOT CMAKE_CROSSCOMPILING)
  # Host data and tools: the CCTV clip through ffmpeg (skips with a message without ffmpeg).
  avc_add_test(vision_cctv_test SOURCES camera/cctv_test.cpp DEPS avc::vision avc::hal_camera LABELS camera host TIMEOUT 300)
endif()
if(TARGET avc::vision AND NOT CMAKE_CROSSCOMPILING AND AVC_BUILD_TOOLS)
  # Simulated sessions from avc-sim (same build): speed error, the seed's finding.
  find_package(nlohmann_json 3 REQUIRED)
  avc_add_test(vision_sim_test SOURCES camera/sim_session_test.cpp
    DEPS avc::vision avc::hal_camera nlohmann_json::nlohmann_json LABELS camera host sim heavy TIMEOUT 900
    ARGS --gtest_filter=-*StopAndGo*:*LongBuses*)
  # The same executable on a stop-and-go session (every stopped vehicle within 5 %; ~1 min
  # Release, over 5 min in the Debug + ASan build: "heavy", run by check.sh in host-release).
  add_test(NAME vision_stop_go_test COMMAND vision_sim_test --gtest_filter=*StopAndGo*)
  set_tests_properties(vision_stop_go_test PROPERTIES TIMEOUT 900 LABELS "camera;host;sim;heavy" SKIP_RETURN_CODE 77)
  # Long buses in stop and go (issue 15; ~1.5 min Release, heavy as above).
  add_test(NAME vision_bus_stop_go_test COMMAND vision_sim_test --gtest_filter=*LongBuses*)
  set_tests_properties(vision_bus_stop_go_test PROPERTIES TIMEOUT 900 LABELS "camera;host;sim;heavy" SKIP_RETURN_CODE 77)
  # GCC 12's -Wrestrict false positive on std::string concatenation at -O3 (GCC bug 105329).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(vision_sim_test PRIVATE -Wno-restrict)
  endif()
  if(TARGET avc-sim)
    add_dependencies(vision_sim_test avc-sim)
  endif()
  # Large vehicles through the avcd program: trucks on their own side plane (issue 15; ~20 s).
  if(TARGET avc-sim AND TARGET avcd)
    avc_add_test(vision_large_vehicle_test SOURCES camera/large_vehicle_speed_test.cpp
      DEPS nlohmann_json::nlohmann_json LABELS camera host sim heavy TIMEOUT 600)
    add_dependencies(vision_large_vehicle_test avc-sim avcd)
  endif()
endif()
