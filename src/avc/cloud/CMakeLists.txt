# Scans -> vehicle clouds: calibration, geometry, background, segmentation, registration, road
# removal, measurements (docs/cloud.md). scanner_geometry.hpp and range_calibration.hpp are
# header only (the simulator includes them too).
avc_add_module(cloud
  SOURCES front_end_config.cpp background_model.cpp road_plane.cpp measurements.cpp static_scene.cpp vehicle_front_end.cpp
          axle_detector.cpp trailer_detector.cpp scan_robustness.cpp stationary.cpp companion_filter.cpp
          weather_repair.cpp reversal.cpp
  DEPS avc::lms200 avc::speed)
