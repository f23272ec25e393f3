# Agreement with PCL 1.13 (host only: these link PCL).
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING)
  include(${CMAKE_CURRENT_LIST_DIR}/../features/synth.cmake)
  include(${CMAKE_CURRENT_LIST_DIR}/pcl_reference.cmake)
  avc_add_test(parity_features_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/parity_test.cpp
    DEPS avc::features avc::pcd avc_pcl_reference avc_features_synth Eigen3::Eigen LABELS parity TIMEOUT 900)
  if(TARGET avc-sim)  # simulator vehicle clouds, when the simulator is built
    target_compile_definitions(parity_features_test PRIVATE AVC_HAVE_SIM=1)
    add_dependencies(parity_features_test avc-sim)
  endif()
endif()

# Generator of the golden files in tests/data/features (run by hand, see its README.md).
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING)
  add_executable(avc-features-golden ${CMAKE_CURRENT_LIST_DIR}/make_golden.cpp)
  target_link_libraries(avc-features-golden PRIVATE avc_pcl_reference avc_features_synth avc::features avc::pcd Eigen3::Eigen)
  target_compile_definitions(avc-features-golden PRIVATE AVC_SHARED_DIR="${AVC_SHARED_DIR}")
  avc_set_target_defaults(avc-features-golden)
endif()
