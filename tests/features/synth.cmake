# The seeded synthetic clouds shared by the features tests, the parity tests and the bench.
if(NOT TARGET avc_features_synth)
  add_library(avc_features_synth STATIC ${CMAKE_CURRENT_LIST_DIR}/synthetic.cpp)
  target_include_directories(avc_features_synth PUBLIC ${CMAKE_CURRENT_LIST_DIR}/..)
  target_link_libraries(avc_features_synth PUBLIC avc::common)
  avc_set_target_defaults(avc_features_synth)
endif()
