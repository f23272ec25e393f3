#include "parity/pcl_reference.hpp"

#include <pcl/features/fpfh.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/vfh.h>
#include <pcl/filters/uniform_sampling.h>
#include <pcl/io/pcd_io.h>
#include <pcl/pcl_config.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <limits>
#include <set>

namespace avc::pclref {

namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const std::vector<PointXYZ>& pts) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->resize(pts.size());
  bool dense = true;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    (*c)[i].x = pts[i].x;
    (*c)[i].y = pts[i].y;
    (*c)[i].z = pts[i].z;
    dense = dense && is_finite(pts[i]);
  }
  c->width = static_cast<std::uint32_t>(pts.size());
  c->height = 1;
  c->is_dense = dense;
  return c;
}
pcl::PointCloud<pcl::Normal>::Ptr to_pcl(const std::vector<Normal>& ns) {
  pcl::PointCloud<pcl::Normal>::Ptr c(new pcl::PointCloud<pcl::Normal>);
  c->resize(ns.size());
  bool dense = true;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    (*c)[i].normal_x = ns[i].nx;
    (*c)[i].normal_y = ns[i].ny;
    (*c)[i].normal_z = ns[i].nz;
    (*c)[i].curvature = ns[i].curvature;
    dense = dense && std::isfinite(ns[i].nx) && std::isfinite(ns[i].ny) && std::isfinite(ns[i].nz);
  }
  c->width = static_cast<std::uint32_t>(ns.size());
  c->height = 1;
  c->is_dense = dense;
  return c;
}
std::vector<Normal> from_pcl(const pcl::PointCloud<pcl::Normal>& c) {
  std::vector<Normal> out(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out[i] = {c[i].normal_x, c[i].normal_y, c[i].normal_z, c[i].curvature};
  return out;
}
}  // namespace

std::string pcl_version() { return PCL_VERSION_PRETTY; }

std::vector<Normal> normals(const std::vector<PointXYZ>& pts, float radius, PointXYZ vp) {
  auto cloud = to_pcl(pts);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>(false)));
  ne.setRadiusSearch(radius);
  ne.setViewPoint(vp.x, vp.y, vp.z);
  pcl::PointCloud<pcl::Normal> out;
  ne.compute(out);
  return from_pcl(out);
}

std::vector<features::Fpfh> fpfh(const std::vector<PointXYZ>& pts, const std::vector<Normal>& ns,
                                 const std::vector<std::uint32_t>& indices, float radius) {
  auto cloud = to_pcl(pts);
  auto normals_c = to_pcl(ns);
  pcl::FPFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fe;
  fe.setInputCloud(cloud);
  fe.setInputNormals(normals_c);
  pcl::IndicesPtr idx(new pcl::Indices(indices.begin(), indices.end()));
  fe.setIndices(idx);
  fe.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>(false)));
  fe.setRadiusSearch(radius);
  pcl::PointCloud<pcl::FPFHSignature33> out;
  fe.compute(out);
  std::vector<features::Fpfh> r(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) std::copy(out[i].histogram, out[i].histogram + 33, r[i].begin());
  return r;
}

features::Vfh vfh(const std::vector<PointXYZ>& pts, const std::vector<Normal>& ns, const features::VfhConfig& cfg) {
  auto cloud = to_pcl(pts);
  auto normals_c = to_pcl(ns);
  pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> ve;
  ve.setInputCloud(cloud);
  ve.setInputNormals(normals_c);
  ve.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>(false)));
  ve.setViewPoint(cfg.viewpoint_m.x, cfg.viewpoint_m.y, cfg.viewpoint_m.z);
  ve.setNormalizeBins(cfg.normalize_bins);
  ve.setNormalizeDistance(cfg.normalize_distances);
  ve.setFillSizeComponent(cfg.size_component);
  pcl::PointCloud<pcl::VFHSignature308> out;
  ve.compute(out);
  features::Vfh r{};
  if (out.size() == 1) std::copy(out[0].histogram, out[0].histogram + 308, r.begin());
  return r;
}

std::vector<std::uint32_t> uniform_sampling(const std::vector<PointXYZ>& pts, float leaf) {
  auto cloud = to_pcl(pts);
  pcl::UniformSampling<pcl::PointXYZ> us(true);
  us.setInputCloud(cloud);
  us.setRadiusSearch(leaf);
  pcl::PointCloud<pcl::PointXYZ> out;
  us.filter(out);
  std::vector<char> removed(pts.size(), 0);
  for (auto i : *us.getRemovedIndices()) removed[static_cast<std::size_t>(i)] = 1;
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!removed[i] && is_finite(pts[i])) kept.push_back(static_cast<std::uint32_t>(i));
  if (kept.size() != out.size()) kept.clear();  // inconsistent: let the test fail loudly
  return kept;
}

std::vector<Normal> integral_normals(const std::vector<PointXYZ>& organised, std::uint32_t width, std::uint32_t height,
                                     float max_depth_change_factor, float normal_smoothing_size, PointXYZ vp) {
  auto cloud = to_pcl(organised);
  cloud->width = width;
  cloud->height = height;
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
  ne.setMaxDepthChangeFactor(max_depth_change_factor);
  ne.setNormalSmoothingSize(normal_smoothing_size);
  ne.setViewPoint(vp.x, vp.y, vp.z);
  ne.setInputCloud(cloud);
  pcl::PointCloud<pcl::Normal> out;
  ne.compute(out);
  return from_pcl(out);
}

std::vector<std::vector<std::uint32_t>> radius_neighbours(const std::vector<PointXYZ>& pts,
                                                          const std::vector<std::uint32_t>& queries, float radius) {
  auto cloud = to_pcl(pts);
  pcl::search::KdTree<pcl::PointXYZ> tree(false);
  tree.setInputCloud(cloud);
  std::vector<std::vector<std::uint32_t>> out;
  pcl::Indices nn;
  std::vector<float> d2;
  for (std::uint32_t q : queries) {
    tree.radiusSearch(static_cast<pcl::index_t>(q), radius, nn, d2);
    out.emplace_back(nn.begin(), nn.end());
  }
  return out;
}

bool load_pcd_xyz(const std::string& path, std::vector<PointXYZ>& out) {
  pcl::PointCloud<pcl::PointXYZ> c;
  if (pcl::io::loadPCDFile(path, c) != 0) return false;
  out.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out[i] = {c[i].x, c[i].y, c[i].z};
  return true;
}

}  // namespace avc::pclref
