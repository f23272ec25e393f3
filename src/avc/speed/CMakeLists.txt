# Speed: the constant-velocity Kalman filter (Gómez et al. 2015 eq. 1), the accumulated mean,
# camera speed tracks and the camera's SpeedSource (speed_source.hpp is the front end's
# interface), the integrals of a speed profile that registration uses (speed_profile.hpp) and
# the camera-free sources: a configured constant and known profiles (speed_sources.hpp).
# Portable: no OpenCV here (avc/vision makes the tracks).
avc_add_module(speed SOURCES kalman_cv.cpp camera_speed_source.cpp speed_profile.cpp speed_sources.cpp
                   camera_speed_chain.cpp camera_speed_reuse.cpp camera_speed_quality.cpp)
