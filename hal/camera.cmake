# Cameras behind hal/include/hal/camera.hpp: V4L2 capture (Linux), .avcf replay, the
# hardware-in-the-loop file camera, and the spec-string factory (camera.device).
avc_add_hal(camera
  SOURCES linux/camera_v4l2.cpp linux/camera_factory.cpp replay/camera_replay.cpp replay/camera_file.cpp
          replay/frames_file.cpp
  DEPS avc::rec avc::hal_recording)
