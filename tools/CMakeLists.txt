# Programs. avcd is the device program (built for every target); the rest are host tools.
add_subdirectory(avcd)
if(AVC_BUILD_TOOLS)
  add_subdirectory(sim)       # avc-sim: traffic simulator and LMS200 emulator
  add_subdirectory(features)  # avc-features: descriptor inspection
  add_subdirectory(collect)   # avc-collect: fleet events from MQTT into SQLite (docs/fleet.md)
  if(AVC_WITH_PCL OR NOT CMAKE_CROSSCOMPILING)
    add_subdirectory(model)   # avc-model, avc-eval: host model compiler (PCL); avc-fingerprint (no PCL)
  endif()
endif()
