# Model blob tests (portable: also run on aarch64 under qemu).
avc_add_test(model_blob_test SOURCES model/model_blob_test.cpp DEPS avc::model LABELS model TIMEOUT 120)
# The committed tiny blob, loaded on every architecture against the x86-64 golden decisions.
avc_add_test(model_tiny_blob_test SOURCES model/tiny_blob_test.cpp DEPS avc::bow avc::model LABELS model TIMEOUT 60)
# The shipped models/default.avcm: loads, under 2 MB, bound to the running defaults (fails until the
# model is rebuilt after a front-end or descriptor default changes).
avc_add_test(model_default_test SOURCES model/default_model_test.cpp DEPS avc::bow avc::pipeline avc::model LABELS model TIMEOUT 120)
# The host model compiler end to end (build twice -> identical bytes, inspect, verify against
# PCL, avcd info, avc-eval report): host-release only (PCL), tools built.
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-eval AND TARGET avc-sim AND TARGET avcd)
  add_test(NAME model_compiler_test COMMAND ${CMAKE_CURRENT_LIST_DIR}/compiler_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_compiler_test PROPERTIES TIMEOUT 900 LABELS "model;host;pcl")
endif()
# The compiler's reject-threshold choice against a brute-force oracle (tools/model, no PCL needed
# by the test itself; the library is built with the host tools).
if(TARGET avc_model_tools)
  avc_add_test(model_reject_threshold_test SOURCES model/reject_threshold_test.cpp DEPS avc_model_tools
               LABELS model TIMEOUT 60)
endif()
# Training from a recorded session directory + labels.csv through avcd's own pipeline: builds,
# label matching (t_start_s and t_unix_s), bad labels, training clouds = avcd replay --export-dir.
if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-eval AND TARGET avc-sim AND TARGET avcd)
  add_test(NAME model_session_training_test
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/session_training_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_session_training_test PROPERTIES TIMEOUT 300 LABELS "model;host;pcl")
endif()
# avc-model labels: a booth log split into each recorded session's labels.csv, then trained on.
if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-sim)
  add_test(NAME model_booth_labels_test
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/booth_labels_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_booth_labels_test PROPERTIES TIMEOUT 300 LABELS "model;host;pcl")
endif()
# avc-model loso (leave-one-subtype-out and transfer tables) on a tiny wide-variety dataset.
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-sim)
  add_test(NAME model_loso_test COMMAND ${CMAKE_CURRENT_LIST_DIR}/loso_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_loso_test PROPERTIES TIMEOUT 300 LABELS "model;host;pcl")
endif()
# The shipped models are not stale: today's simulator, front end and descriptors give the features
# each was built from (models/NAME.features.txt, written by tools/build_models.sh); fails naming
# the model file and the rebuild command. Host builds (debug too: avc-fingerprint needs no PCL).
if(NOT CMAKE_CROSSCOMPILING AND TARGET avc-fingerprint AND TARGET avc-sim AND TARGET avcd)
  foreach(m default rs232)
    add_test(NAME model_fingerprint_${m}
             COMMAND ${CMAKE_CURRENT_LIST_DIR}/fingerprint_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${m})
    set_tests_properties(model_fingerprint_${m} PROPERTIES TIMEOUT 300 LABELS "model;host")
  endforeach()
endif()
