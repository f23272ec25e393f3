# Vision: camera speed estimation after Gómez et al. 2015 §2.1 (ROI, MOG2, blobs, KLT, camera
# model, Kalman + accumulated mean). OpenCV core, imgproc and video only (no videoio/highgui).
if(AVC_WITH_OPENCV)
  avc_add_module(vision
    SOURCES camera_model.cpp binary_mask.cpp speed_estimator.cpp speed_estimator_stages.cpp
    speed_estimator_pixels.cpp ghost_filter.cpp gaussian_mixture.cpp lane_band.cpp
    DEPS avc::speed avc::opencv)
  # The per-pixel mask loops are optimized (and vectorized) in every build type, so that the
  # Debug + ASan suite processes frames at a usable rate; they are byte AND/OR loops, exact in
  # any build.
  set_source_files_properties(binary_mask.cpp gaussian_mixture.cpp PROPERTIES COMPILE_OPTIONS "-O3")
endif()
