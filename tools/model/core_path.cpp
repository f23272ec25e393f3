// The device's descriptor path (avc::features, no PCL) for the tools: avc-eval classifies with it,
// avc-model verify compares it with the PCL path.
#include "avc/features/descriptor_workspace.hpp"
#include "compiler.hpp"

namespace avc::tools {

std::string core_descriptors(std::span<const PointXYZ> cloud, const features::DescriptorConfig& cfg, Descriptors* out) {
  // One workspace, reserved once (as on the device) and reused: a tool runs one configuration.
  static features::DescriptorWorkspace ws;
  static bool reserved = false;
  if (!reserved) {
    if (ws.reserve(cfg) != Status::Ok) return "features: invalid descriptor configuration";
    reserved = true;
  }
  *out = Descriptors{};
  out->points_in = static_cast<std::uint32_t>(cloud.size());
  const Status s = ws.compute(cloud);
  const features::DescriptorStats& st = ws.stats();
  out->points_used = st.points_used;
  out->normals_undefined = st.normals_undefined;
  if (s != Status::Ok) return std::string("features: compute failed: ") + to_string(s);
  if (!ws.vfh_valid()) return "features: no VFH (too few points)";
  const auto keys = ws.keypoints();
  const auto fpfh = ws.fpfh();
  out->keypoints = static_cast<std::uint32_t>(fpfh.size());
  out->fpfh.reserve(fpfh.size() * 33);
  for (std::size_t i = 0; i < fpfh.size(); ++i) {
    out->fpfh.insert(out->fpfh.end(), fpfh[i].begin(), fpfh[i].end());
    out->keypoint_xyz.push_back(cloud[keys[i]]);
  }
  for (std::size_t b = 0; b < 308; ++b) out->vfh[b] = ws.vfh()[b];
  return "";
}

}  // namespace avc::tools
