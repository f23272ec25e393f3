# avc-features: normals / fpfh / vfh inspection (cmd_descriptors.cpp) and `cloud` (cmd_cloud.cpp,
# the cloud front end's part). cmd_cloud_stub.cpp holds a weak cloud_main so the tool links
# without it.
add_executable(avc-features main.cpp cmd_descriptors.cpp cmd_cloud_stub.cpp)
target_link_libraries(avc-features PRIVATE avc::features avc::pcd)
avc_set_target_defaults(avc-features)

# The `cloud` subcommand. Its owner may provide cloud.cmake (sources and deps for avc-features);
# otherwise cmd_cloud.cpp is added with the libraries it includes, when they exist.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cloud.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/cloud.cmake)
elseif(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_cloud.cpp AND TARGET avc::cloud AND TARGET avc::hal_recording)
  target_sources(avc-features PRIVATE cmd_cloud.cpp)
  target_link_libraries(avc-features PRIVATE avc::cloud avc::lms200 avc::hal_recording avc::hal_session)
endif()
