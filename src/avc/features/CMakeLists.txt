# Descriptor stage (normals, keypoints, FPFH, VFH): avc::features. No PCL, no OS headers.
avc_add_module(features SOURCES
  radius_grid.cpp flann_kdtree.cpp pca_normals.cpp organised_normals.cpp uniform_sampling.cpp
  pair_features.cpp fpfh.cpp vfh.cpp descriptor_workspace.cpp)

# No errno from sqrt and no FP-exception traps let the batched float pair kernel (fpfh.cpp) be
# if-converted and vectorised. Neither changes a result: IEEE +-*/ and sqrt stay correctly
# rounded, contraction stays off (-ffp-contract=off), no reassociation is allowed.
target_compile_options(avc_features PRIVATE -fno-math-errno -fno-trapping-math)

# PCD v0.7 reader/writer over byte spans (no file I/O): avc::pcd, for tools and tests.
avc_add_module(pcd SOURCES pcd.cpp)
