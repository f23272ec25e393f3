# Cameras behind hal/include/hal/camera.hpp: V4L2 capture (Linux) and .avcf replay.
avc_add_hal(camera
  SOURCES linux/camera_v4l2.cpp replay/camera_replay.cpp replay/frames_file.cpp
  DEPS avc::rec)
