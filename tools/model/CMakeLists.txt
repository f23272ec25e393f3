# Host model compiler and evaluation (avc-model and avc-eval built with AVC_WITH_PCL; the
# PCL-free library and avc-fingerprint on every host build, for the shipped models' staleness
# test in the debug build: tests/model/fingerprint_test.sh).
#   avc-model: build (PCL features, k-means, liblinear SVM), inspect, verify (core vs PCL)
#   avc-eval:  the device's classification path (front end -> avc::features -> avc::bow), no PCL
# PCL is confined to pcl_features.cpp (it compiles slowly).

# Shared, PCL-free: datasets, labels, the front end on sessions, the core descriptor path, caches.
# Front-end clouds come from avcd's own pipeline (avcd_app, capture mode: capture.cpp).
add_library(avc_model_tools STATIC dataset.cpp samples.cpp core_path.cpp capture.cpp session_labels.cpp data_source.cpp
            reject_threshold.cpp)
target_include_directories(avc_model_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(avc_model_tools PUBLIC avcd_app avc::hal_model_file avc::hal_session avc::pipeline avc::bow avc::model avc::features avc::pcd avc::cloud
                      avc::lms200 avc::rec)
avc_set_target_defaults(avc_model_tools)

# The features a shipped model was trained on, as today's code computes them (tools/build_models.sh).
add_executable(avc-fingerprint fingerprint_main.cpp)
target_link_libraries(avc-fingerprint PRIVATE avc_model_tools)
avc_set_target_defaults(avc-fingerprint)
target_compile_options(avc-fingerprint PRIVATE -Wno-null-dereference)
if(NOT AVC_WITH_PCL)
  target_compile_options(avc_model_tools PRIVATE -Wno-null-dereference)
  return()
endif()

add_executable(avc-model avc_model_main.cpp booth_labels.cpp inspect.cpp loso.cpp compiler.cpp kmeans.cpp svm_train.cpp
               pcl_features.cpp)
target_link_libraries(avc-model PRIVATE avc_model_tools avc::pcl avc::liblinear)
avc_set_target_defaults(avc-model)

add_executable(avc-eval avc_eval_main.cpp)
target_link_libraries(avc-eval PRIVATE avc_model_tools)
target_compile_definitions(avc-eval PRIVATE AVC_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
avc_set_target_defaults(avc-eval)

# nlohmann-json trips GCC's middle-end -Wnull-dereference after inlining (not suppressible as a
# system header); host tools only.
foreach(t avc_model_tools avc-model avc-eval)
  target_compile_options(${t} PRIVATE -Wno-null-dereference)
endforeach()
