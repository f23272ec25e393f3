# Bag of visual words on the device: vocabulary KD-tree (nanoflann, DIM 33), tf-idf (seed 000
# eq. 2), geometry features and the three classification heads (SVM, inverted-index vote, VFH NN).
avc_add_module(bow SOURCES vocabulary.cpp tfidf.cpp geometry.cpp classifier.cpp front_end_params.cpp
               DEPS avc::model avc::nanoflann)
