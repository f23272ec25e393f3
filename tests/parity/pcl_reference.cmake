# PCL 1.13 reference runs (one translation unit with PCL), shared by the parity tests, the
# golden generator and the bench. Host only.
if(NOT TARGET avc_pcl_reference)
  add_library(avc_pcl_reference STATIC ${CMAKE_CURRENT_LIST_DIR}/pcl_reference.cpp)
  target_include_directories(avc_pcl_reference PUBLIC ${CMAKE_CURRENT_LIST_DIR}/..)
  target_link_libraries(avc_pcl_reference PUBLIC avc::common avc::features PRIVATE avc::pcl)
  avc_set_target_defaults(avc_pcl_reference)
endif()
