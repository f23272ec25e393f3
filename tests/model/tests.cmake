# Model blob tests (portable: also run on aarch64 under qemu).
avc_add_test(model_blob_test SOURCES model/model_blob_test.cpp DEPS avc::model LABELS model TIMEOUT 120)
# The committed tiny blob, loaded on every architecture against the x86-64 golden decisions.
avc_add_test(model_tiny_blob_test SOURCES model/tiny_blob_test.cpp DEPS avc::bow avc::model LABELS model TIMEOUT 60)
# The shipped models/default.avcm: loads, under 2 MB, bound to the running defaults (fails until the
# model is rebuilt after a front-end or descriptor default changes).
avc_add_test(model_default_test SOURCES model/default_model_test.cpp DEPS avc::bow avc::model LABELS model TIMEOUT 120)
