# The traffic simulator part of avc-sim (`avc-sim session`, `avc-sim dataset`), docs/simulator.md.
#   avc_simcore  geometry, vehicles, sensor physics, traffic, recording, camera: C++ and the
#                project's codec only, so it also builds for aarch64 (tests/sim includes this
#                file when the tools are off, to check that both architectures give the same bytes)
#   avc_simlib   + JSON outputs, the session / dataset directories and the command line (host)
# Static libraries, so tests, benchmarks and other tools can link them.
if(NOT TARGET avc_simcore)
  set(_sim_dir ${CMAKE_CURRENT_LIST_DIR}/simulator)
  add_library(avc_simcore STATIC
    ${_sim_dir}/body.cpp
    ${_sim_dir}/vehicle_factory.cpp
    ${_sim_dir}/vehicle_parts.cpp
    ${_sim_dir}/broad_variety.cpp
    ${_sim_dir}/vehicles_cars.cpp
    ${_sim_dir}/vehicles_vans_pickups.cpp
    ${_sim_dir}/vehicles_trucks_buses.cpp
    ${_sim_dir}/vehicles_bikes.cpp
    ${_sim_dir}/vehicles_combos.cpp
    ${_sim_dir}/motion.cpp
    ${_sim_dir}/scene.cpp
    ${_sim_dir}/scanner.cpp
    ${_sim_dir}/recording.cpp
    ${_sim_dir}/camera.cpp
    ${_sim_dir}/camera_texture.cpp
    ${_sim_dir}/camera_static.cpp
    ${_sim_dir}/session.cpp
    ${_sim_dir}/weather.cpp
    ${_sim_dir}/hard_cases.cpp)
  target_include_directories(avc_simcore PUBLIC ${_sim_dir})
  target_link_libraries(avc_simcore PUBLIC avc::lms200 avc::rec)
  avc_set_target_defaults(avc_simcore)
endif()
if(TARGET avc_sim_parts AND NOT TARGET avc_simlib)
  find_package(nlohmann_json 3 REQUIRED)
  add_library(avc_simlib STATIC
    ${CMAKE_CURRENT_LIST_DIR}/simulator/session_io.cpp
    ${CMAKE_CURRENT_LIST_DIR}/simulator/cli.cpp)
  target_link_libraries(avc_simlib PUBLIC avc_simcore nlohmann_json::nlohmann_json)
  avc_set_target_defaults(avc_simlib)
  target_link_libraries(avc_sim_parts INTERFACE avc_simlib)
endif()
