# avcd's run / replay / info commands as a static library (included by tools/avcd/CMakeLists.txt; main.cpp dispatches to tools/avcd/app/commands.hpp).
# Optional modules are linked when their targets exist, so this file configures at any stage
# of the tree (AVCD_HAVE_<X> compile definitions tell the sources which ones are present).
set(_avcd_app_dir ${CMAKE_CURRENT_LIST_DIR}/app)
find_package(Threads REQUIRED)
# The parts that need no other stage: durable event log, counters and status line, signals and
# sd_notify.
add_library(avcd_app_base STATIC
  ${_avcd_app_dir}/event_log.cpp
  ${_avcd_app_dir}/log_line.cpp
  ${_avcd_app_dir}/counters.cpp
  ${_avcd_app_dir}/daemon.cpp)
target_include_directories(avcd_app_base PUBLIC ${_avcd_app_dir})
target_link_libraries(avcd_app_base PUBLIC avc::pipeline)
avc_set_target_defaults(avcd_app_base)

# [uplink]: events to an MQTT broker (libmosquitto), store-and-forward from the event log.
include(${CMAKE_CURRENT_LIST_DIR}/uplink/uplink.cmake)

add_library(avcd_app STATIC
  ${_avcd_app_dir}/config.cpp
  ${_avcd_app_dir}/link_budget.cpp
  ${_avcd_app_dir}/export.cpp
  ${_avcd_app_dir}/runtime.cpp
  ${_avcd_app_dir}/memory_trim.cpp
  ${_avcd_app_dir}/startup.cpp
  ${_avcd_app_dir}/serial_source.cpp
  ${_avcd_app_dir}/camera_worker.cpp
  ${_avcd_app_dir}/processor.cpp
  ${_avcd_app_dir}/supervisor.cpp
  ${_avcd_app_dir}/session_recorder.cpp
  ${_avcd_app_dir}/run.cpp
  ${_avcd_app_dir}/replay.cpp
  ${_avcd_app_dir}/info.cpp
  ${_avcd_app_dir}/toll.cpp)
target_include_directories(avcd_app PUBLIC ${_avcd_app_dir})
target_link_libraries(avcd_app PUBLIC avcd_app_base avcd_uplink avc::pipeline avc::lms200 avc::rec avc::hal
                      avc::cloud avc::features avc::pcd avc::bow avc::model avc::speed
                      avc::hal_model_file avc::hal_serial avc::hal_lms200 avc::hal_recording avc::hal_session avc::hal_camera avc::hal_gpio
                      Threads::Threads)
foreach(_dep IN ITEMS vision)
  if(TARGET avc_${_dep})
    target_link_libraries(avcd_app PUBLIC avc::${_dep})
    string(TOUPPER ${_dep} _DEP)
    target_compile_definitions(avcd_app PUBLIC AVCD_HAVE_${_DEP}=1)
  endif()
endforeach()
avc_set_target_defaults(avcd_app)
