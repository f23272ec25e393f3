// The camera renderer's static scene, ray cast once per pixel: road, markings, kerbs, the back
// wall with posters and hedges, the scanner's pole and housing, static shadows (camera_impl.hpp).
#include <algorithm>
#include <cmath>

#include "camera_impl.hpp"
#include "det_math.hpp"

namespace avc::sim {

void CameraRenderer::Impl::build_static() {
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  dir.resize(n);
  amb.assign(n, 0.0f);
  sun.assign(n, 0.0f);
  gx.assign(n, std::nanf(""));
  gy.assign(n, std::nanf(""));
  gz.assign(n, std::nanf(""));
  world_x.assign(n, 0.0f);
  fpn.resize(n);
  F.assign(n, 0.0f);
  G.assign(n, 0.0f);
  const std::uint32_t sd = static_cast<std::uint32_t>(seed & 0xFFFFFFFFu);
  Rng r(derive_seed(seed, 1));
  // Static furniture for the camera only: the scanner's pole and housing behind the near kerb.
  Furniture furniture;
  furniture.pole_y = sc.lateral_m - 0.22;
  furniture.pole_r = 0.06;
  furniture.pole_top = sc.height_m + 0.25;
  const bool tree_shadows = r.chance(0.5);
  const double posters_seed = r.uniform(0, 1000);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      const Vec3d pc{(u - cam.cx_px) / cam.fx_px, (v - cam.cy_px) / cam.fy_px, 1.0};
      Vec3d d = mul(R, pc);
      const double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      d = {d[0] / l, d[1] / l, d[2] / l};
      dir[k] = d;
      fpn[k] = static_cast<float>(1.2 * (hash01(u, v, sd + 5) - 0.5) + (hash01(u, v, sd + 6) < 0.0002 ? 40.0 : 0.0));
      double t_hit = 1e9;
      Vec3d nrm{0, 0, 1};
      Material m = Material::Concrete;
      double tt, ci;
      Material mm;
      if (cast_static(lane, C, d, 80.0, &tt, &mm, &ci)) {
        t_hit = tt;
        m = mm;
      }
      cast_furniture(d, furniture, &t_hit, &m);
      if (t_hit > 1e8) {
        amb[k] = 0.8f;
        continue;
      }
      const Vec3d P{C[0] + t_hit * d[0], C[1] + t_hit * d[1], C[2] + t_hit * d[2]};
      world_x[k] = static_cast<float>(P[0]);
      const double albedo = surface_albedo(m, P, sd, posters_seed, k, &nrm);
      const double direct = direct_light(P, nrm, furniture, sd, tree_shadows);
      amb[k] = static_cast<float>(albedo * e_amb);
      sun[k] = static_cast<float>(albedo * e_sun * direct);
    }
  }
  build_tables();
}

void CameraRenderer::Impl::cast_furniture(const Vec3d& d, const Furniture& f, double* t_hit, Material* m) const {
  // Scanner pole (vertical cylinder at x = 0).
  const double pole_y = f.pole_y, pole_r = f.pole_r, pole_top = f.pole_top;
  const double px = C[0], py = C[1] - pole_y;
  const double a = d[0] * d[0] + d[1] * d[1], b = 2 * (px * d[0] + py * d[1]), c = px * px + py * py - pole_r * pole_r;
  const double disc = b * b - 4 * a * c;
  if (disc > 0) {
    const double t0 = (-b - std::sqrt(disc)) / (2 * a);
    const double z = C[2] + t0 * d[2];
    if (t0 > 0 && t0 < *t_hit && z < pole_top) {
      *t_hit = t0;
      *m = Material::Chrome;
    }
  }
  // LMS200 housing: 0.16 x 0.16 x 0.2 m box on the pole's lane side.
  const double bx0 = -0.08, bx1 = 0.08, by0 = sc.lateral_m - 0.12, by1 = sc.lateral_m + 0.06, bz0 = sc.height_m - 0.12,
               bz1 = sc.height_m + 0.1;
  double t0 = 0, t1 = 1e9;
  bool hit = true;
  const double lo[3] = {bx0, by0, bz0}, hi[3] = {bx1, by1, bz1};
  for (int ax = 0; ax < 3 && hit; ++ax) {
    const double o = C[static_cast<std::size_t>(ax)], dd = d[static_cast<std::size_t>(ax)];
    if (std::fabs(dd) < 1e-12) {
      if (o < lo[ax] || o > hi[ax]) hit = false;
      continue;
    }
    double ta = (lo[ax] - o) / dd, tb = (hi[ax] - o) / dd;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) hit = false;
  }
  if (hit && t0 < *t_hit) {
    *t_hit = t0;
    *m = Material::Lamp;
  }
}

double CameraRenderer::Impl::surface_albedo(Material m, const Vec3d& P, std::uint32_t sd, double posters_seed,
                                            std::size_t k, Vec3d* normal) {
  const double y = P[1], x = P[0];
  const bool on_wall = std::fabs(y - lane.back_wall_y) < 0.01 && P[2] > 0.16;
  double albedo = 0.3;
  Vec3d& nrm = *normal;
  switch (m) {
    case Material::Road:
    case Material::Marking: {
      double a = 0.22 + 0.10 * (fbm(x * 0.7, y * 0.7, sd + 31, 4) - 0.5) +
                 0.08 * (hash01(static_cast<std::int64_t>(x * 300), static_cast<std::int64_t>(y * 300), sd + 32) - 0.5);
      // Patches, cracks and the oil stain down the middle of the lane.
      const double pch = vnoise(x * 0.25, y * 0.6, sd + 33);
      if (pch > 0.72) a *= 0.8;
      if (std::fabs(vnoise(x * 1.3, y * 1.3, sd + 34) - 0.5) < 0.006 && vnoise(x * 0.2, y * 0.2, sd + 37) > 0.55)
        a *= 0.6;
      a *= 1.0 - 0.3 * dm::exp(-((y - lane.centre_y()) * (y - lane.centre_y())) / 0.25) * vnoise(x * 0.5, 0.0, sd + 35);
      if (m == Material::Marking) a = 0.62 + 0.12 * (fbm(x * 4, y * 4, sd + 36, 2) - 0.5);
      albedo = a;
      nrm = {0, 0, 1};
      gx[k] = static_cast<float>(x);
      gy[k] = static_cast<float>(y);
      gz[k] = static_cast<float>(P[2]);
      break;
    }
    case Material::Concrete: {
      if (on_wall) {
        // Back wall: concrete panels, posters and a hedge.
        double a = 0.45 + 0.1 * (fbm(x * 2, P[2] * 2, sd + 41, 3) - 0.5);
        if (std::fmod(std::fabs(x + 100.0), 2.5) < 0.02) a *= 0.6;
        const double hedge = 0.9 + 0.5 * vnoise(x * 0.2, 0.0, sd + 42);
        if (P[2] < hedge && vnoise(x * 0.15, 3.0, sd + 43) > 0.45) {
          a = 0.12 + 0.18 * fbm(x * 9, P[2] * 9, sd + 44, 3);
        }
        const auto cell = static_cast<std::int64_t>(std::floor((x + posters_seed) / 3.0));
        const double pu = std::fmod(x + posters_seed + 3000.0, 3.0);
        if (hash01(cell, 1, sd + 45) < 0.45 && pu > 0.5 && pu < 1.9 && P[2] > 1.0 && P[2] < 2.1) {
          // A poster: a picture (smooth blobs) over a title and lines of text.
          const double lum = hash01(cell, 2, sd + 46);
          const double pz = (P[2] - 1.0) / 1.1;  // 0 bottom .. 1 top
          a = 0.25 + 0.5 * lum + 0.35 * (fbm(x * 1.5 + static_cast<double>(cell), P[2] * 1.5, sd + 48, 3) - 0.5);
          if (pz < 0.35) {
            const double line = std::fmod(pz * 14.0, 1.0);
            const double word = vnoise(x * 9.0, std::floor(pz * 14.0), sd + 47);
            a = (line < 0.45 && word > 0.35) ? 0.12 : 0.85;
          } else if (pz > 0.82 && pz < 0.95 && vnoise(x * 5.0, 7.0, sd + 49) > 0.3) {
            a = 0.9 - 0.8 * lum;
          }
        }
        albedo = a;
        nrm = {0, 1, 0};
      } else {
        double a = 0.42 + 0.08 * (fbm(x, y, sd + 51, 3) - 0.5);
        if (std::fmod(std::fabs(x + 100.0), 1.2) < 0.012) a *= 0.7;
        albedo = a;
        nrm = (P[2] > 0.01 && std::fabs(P[2] - std::round(P[2] * 100) / 100) < 1e-9) ? Vec3d{0, 0, 1} : Vec3d{0, 0, 1};
        gx[k] = static_cast<float>(x);
        gy[k] = static_cast<float>(y);
        gz[k] = static_cast<float>(P[2]);
      }
      break;
    }
    case Material::Metal: {  // bollard: yellow/black bands
      albedo = std::fmod(P[2], 0.2) < 0.1 ? 0.7 : 0.1;
      nrm = {0, 1, 0};
      break;
    }
    case Material::Chrome:
      albedo = 0.5;
      nrm = {0, 1, 0};
      break;
    case Material::Lamp:
      albedo = 0.65;
      nrm = {0, 1, 0};
      break;
    default: albedo = 0.4; break;
  }
  return albedo;
}

double CameraRenderer::Impl::direct_light(const Vec3d& P, const Vec3d& nrm, const Furniture& fu, std::uint32_t sd,
                                          bool tree_shadows) const {
  const double pole_y = fu.pole_y, pole_r = fu.pole_r, pole_top = fu.pole_top;
  // Direct light with static shadows: back wall, scanner pole, optional tree canopies.
  double direct = std::max(0.0, nrm[0] * sun_dir[0] + nrm[1] * sun_dir[1] + nrm[2] * sun_dir[2]);
  if (direct > 0.0) {
    if (sun_dir[1] < -1e-6 && P[1] > lane.back_wall_y + 0.01) {
      const double lam = (lane.back_wall_y - P[1]) / sun_dir[1];
      if (P[2] + lam * sun_dir[2] < ground_height(lane, lane.back_wall_y - 0.1) + 2.6) direct = 0.0;
    }
    if (std::fabs(sun_dir[1]) > 1e-6) {
      const double lam = (pole_y - P[1]) / sun_dir[1];
      const double xx = P[0] + lam * sun_dir[0], zz = P[2] + lam * sun_dir[2];
      if (lam > 0 && std::fabs(xx) < pole_r && zz < pole_top) direct = 0.0;
    }
    if (tree_shadows) {
      // Canopy shadows with soft edges and sun flecks.
      const double f = fbm(P[0] * 0.45 + 0.3 * P[2], P[1] * 0.45, sd + 61, 5);
      direct *= 1.0 - 0.85 * clamp01((f - 0.55) / 0.06);
    }
  }
  return direct;
}

void CameraRenderer::Impl::build_tables() {
  const std::uint32_t sd = static_cast<std::uint32_t>(seed & 0xFFFFFFFFu);
  sigma_lut.resize(256);
  for (std::size_t i = 0; i < 256; ++i) sigma_lut[i] = 1.3 + 0.12 * std::sqrt(static_cast<double>(i));
  // Gaussian noise table (Box-Muller from the deterministic generator).
  noise.resize(1u << 18);
  Rng nr(derive_seed(seed, 2));
  for (float& x : noise) x = static_cast<float>(nr.normal());
  // Moving cloud-shadow profile along x (partly cloudy skies).
  cloud_profile.resize(4096);
  for (std::size_t i = 0; i < cloud_profile.size(); ++i) {
    const double f = fbm(static_cast<double>(i) * 0.02, 0.5, sd + 71, 4);
    cloud_profile[i] = static_cast<float>(clamp01((f - 0.45) * 6.0));
  }
}

}  // namespace avc::sim
