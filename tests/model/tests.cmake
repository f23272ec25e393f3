# Model blob tests (portable: also run on aarch64 under qemu).
avc_add_test(model_blob_test SOURCES model/model_blob_test.cpp DEPS avc::model LABELS model TIMEOUT 120)
# The committed tiny blob, loaded on every architecture against the x86-64 golden decisions.
avc_add_test(model_tiny_blob_test SOURCES model/tiny_blob_test.cpp DEPS avc::bow avc::model LABELS model TIMEOUT 60)
# The shipped models/default.avcm: loads, under 2 MB, bound to the running defaults (fails until the
# model is rebuilt after a front-end or descriptor default changes).
avc_add_test(model_default_test SOURCES model/default_model_test.cpp DEPS avc::bow avc::model LABELS model TIMEOUT 120)
# The host model compiler end to end (build twice -> identical bytes, inspect, verify against
# PCL, avcd info, avc-eval report): host-release only (PCL), tools built.
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-eval AND TARGET avc-sim AND TARGET avcd)
  add_test(NAME model_compiler_test COMMAND ${CMAKE_CURRENT_LIST_DIR}/compiler_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_compiler_test PROPERTIES TIMEOUT 900 LABELS "model;host;pcl")
endif()
# avc-model loso (leave-one-subtype-out and transfer tables) on a tiny wide-variety dataset.
if(AVC_WITH_PCL AND NOT CMAKE_CROSSCOMPILING AND TARGET avc-model AND TARGET avc-sim)
  add_test(NAME model_loso_test COMMAND ${CMAKE_CURRENT_LIST_DIR}/loso_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(model_loso_test PROPERTIES TIMEOUT 300 LABELS "model;host;pcl")
endif()
