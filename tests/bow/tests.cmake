# Bag-of-words tests: KD-tree vs brute force, tf-idf, heads vs direct computation, no-alloc.
# Portable: also run on aarch64 under qemu.
avc_add_test(bow_vocabulary_test SOURCES bow/vocabulary_test.cpp DEPS avc::bow LABELS bow TIMEOUT 120)
avc_add_test(bow_classifier_test SOURCES bow/classifier_test.cpp DEPS avc::bow LABELS bow TIMEOUT 120)
