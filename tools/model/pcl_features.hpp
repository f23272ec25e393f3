// The reference feature path of the model compiler: normals, keypoints, FPFH and VFH computed by
// PCL 1.13 itself (pcl::NormalEstimation, pcl::UniformSampling, pcl::FPFHEstimation,
// pcl::VFHEstimation) with exactly the parameters of a features::DescriptorConfig, following the
// core's definitions (avc/features, docs/features.md):
//   1. drop non-finite points;
//   2. PCA normals, radius normals.radius_m, flipped toward normals.viewpoint_m;
//   3. drop the points whose normal is undefined -> the surface S;
//   4. keypoints = UniformSampling(S, keypoints.leaf_m);
//   5. FPFH at the keypoints with S (and its normals) as the search surface, radius fpfh.radius_m;
//   6. VFH of S with vfh.viewpoint_m and the VFH flags.
// This is the only translation unit of the tools that includes PCL headers.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "avc/common/geometry.hpp"
#include "avc/features/config.hpp"
#include "descriptors.hpp"

namespace avc::tools {

/// @return "" on success, else why (e.g. a DescriptorConfig option PCL 1.13 cannot compute).
std::string pcl_descriptors(std::span<const PointXYZ> cloud, const features::DescriptorConfig& cfg, Descriptors* out);

}  // namespace avc::tools
