# Descriptor stage tests (portable: also run on the aarch64 build under qemu).
include(${CMAKE_CURRENT_LIST_DIR}/synth.cmake)

set(_f ${CMAKE_CURRENT_LIST_DIR})
avc_add_test(features_neighbours_test SOURCES ${_f}/neighbours_test.cpp
  DEPS avc::features avc_features_synth LABELS features TIMEOUT 120)
avc_add_test(features_normals_test SOURCES ${_f}/normals_test.cpp
  DEPS avc::features avc_features_synth Eigen3::Eigen LABELS features TIMEOUT 120)
avc_add_test(features_descriptors_test SOURCES ${_f}/descriptors_test.cpp
  DEPS avc::features avc_features_synth LABELS features TIMEOUT 300)
avc_add_test(features_fixed_test SOURCES ${_f}/fixed_test.cpp
  DEPS avc::features avc_features_synth LABELS features TIMEOUT 300)
avc_add_test(features_noalloc_test SOURCES ${_f}/noalloc_test.cpp
  DEPS avc::features avc_features_synth LABELS features TIMEOUT 300)
avc_add_test(features_pcd_test SOURCES ${_f}/pcd_test.cpp DEPS avc::pcd LABELS features TIMEOUT 60)
avc_add_test(features_golden_test SOURCES ${_f}/golden_test.cpp DEPS avc::features LABELS features TIMEOUT 300)
if(TARGET avc-features AND NOT CMAKE_CROSSCOMPILING)
  avc_add_test(features_tool_test SOURCES ${_f}/tool_test.cpp LABELS features TIMEOUT 120)
  add_dependencies(features_tool_test avc-features)
endif()
