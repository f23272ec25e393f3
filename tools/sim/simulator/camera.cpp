#include "camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "camera_impl.hpp"
#include "det_math.hpp"

namespace avc::sim {

double CameraRenderer::Impl::sun_factor(double t) {
  if (sky == 2) return 0.0;
  // Cloud events: the sun is covered for a while; transitions take ev_ramp seconds.
  while (t > ev_start + ev_dur + ev_ramp && t >= ev_t) {
    ev_start = ev_t;
    ev_dur = ev_rng.uniform(3.0, sky == 1 ? 25.0 : 12.0);
    ev_ramp = ev_rng.uniform(0.2, 1.5);
    ev_depth = ev_rng.uniform(0.5, 0.9);
    ev_t = ev_start + ev_dur + ev_ramp + ev_rng.uniform(sky == 1 ? 10.0 : 40.0, sky == 1 ? 60.0 : 180.0);
  }
  double f = 1.0;
  if (t >= ev_start && t <= ev_start + ev_dur + 2 * ev_ramp) {
    const double a = t - ev_start;
    double cover;
    if (a < ev_ramp)
      cover = a / ev_ramp;
    else if (a < ev_ramp + ev_dur)
      cover = 1.0;
    else
      cover = 1.0 - (a - ev_ramp - ev_dur) / ev_ramp;
    f = 1.0 - ev_depth * clamp01(cover);
  }
  return f;
}

CameraRenderer::CameraRenderer(const CameraConfig& cam, const LaneConfig& lane, const ScannerConfig& scanner,
                               std::uint64_t seed)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cam = cam;
  m.lane = lane;
  m.sc = scanner;
  m.seed = seed;
  m.W = cam.width_px;
  m.H = cam.height_px;
  m.R = cam.rotation();
  m.C = cam.position_m;
  Rng r(seed);
  const double u = r.uniform();
  m.sky = u < 0.5 ? 0 : (u < 0.8 ? 1 : 2);
  const double elev = r.uniform(25.0, 80.0), az = r.uniform(0.0, 360.0);
  double se, ce, sa, ca;
  dm::sincos(elev * dm::kDegToRad, &se, &ce);
  dm::sincos(az * dm::kDegToRad, &sa, &ca);
  m.sun_dir = {ce * ca, ce * sa, se};
  if (m.sky == 2) {
    m.e_sun = 0.0;
    m.e_amb = 0.75;
  } else {
    m.e_sun = r.uniform(0.55, 0.7);
    m.e_amb = r.uniform(0.25, 0.4);
  }
  m.ev_rng.reseed(derive_seed(seed, 9));
  m.ev_t = m.ev_rng.uniform(5.0, m.sky == 1 ? 30.0 : 120.0);
  m.ev_start = -1e9;
  m.ev_dur = 0.0;
  const double wind_speed = r.uniform(0.8, 4.0);
  m.wind = wind_speed * (r.chance(0.5) ? 1.0 : -1.0);
  m.slow_phase = r.uniform(0.0, dm::kTwoPi);
  m.build_static();
  // Visible lane-x interval at the lane centre's distance.
  const double Z = cam.position_m[1] - lane.centre_y();
  view_x0_ = cam.position_m[0] - 0.5 * cam.width_px * Z / cam.fx_px - 0.5;
  view_x1_ = cam.position_m[0] + 0.5 * cam.width_px * Z / cam.fx_px + 0.5;
}

CameraRenderer::~CameraRenderer() = default;

const char* CameraRenderer::sky() const {
  return impl_->sky == 0 ? "sunny" : (impl_->sky == 1 ? "partly_cloudy" : "overcast");
}

void CameraRenderer::forget_except(const std::vector<int>& keep) {
  for (auto it = impl_->tex.begin(); it != impl_->tex.end();) {
    if (std::find(keep.begin(), keep.end(), it->first) == keep.end())
      it = impl_->tex.erase(it);
    else
      ++it;
  }
}

std::vector<CameraRenderer::Impl::Pose> CameraRenderer::Impl::poses_at(double t,
                                                                       const std::vector<const SimObject*>& objects) {
  std::vector<Pose> poses;
  for (const SimObject* o : objects) {
    const int key = o->pedestrian ? 1000000 + o->id : o->id;
    auto it = tex.find(key);
    if (it == tex.end()) {
      it = tex.emplace(key,
                       build_texture(*o->body,
                                     static_cast<std::uint32_t>(derive_seed(seed, 50, static_cast<std::uint64_t>(key))),
                                     o->pedestrian))
               .first;
    }
    Pose p{};
    p.o = o;
    p.tx = it->second.get();
    o->pose(t, &p.xf, &p.yc);
    dm::sincos(o->heading_rad, &p.sh, &p.ch);
    // Which side faces the camera: +v (sigma = 1) or -v.
    const double lx = -p.sh, ly = p.ch;
    p.sigma = (lx * (C[0] - p.xf) + ly * (C[1] - p.yc)) >= 0 ? 1.0 : -1.0;
    p.dist = std::fabs(C[1] - p.yc);
    p.speed = o->profile.speed(t);
    p.travelled = o->profile.distance(t);
    for (std::size_t wi = 0; wi < p.tx->wheels.size() && wi < 8; ++wi)
      dm::sincos(p.travelled / p.tx->wheels[wi].R, &p.ws[wi], &p.wc[wi]);
    poses.push_back(p);
  }
  std::sort(poses.begin(), poses.end(), [](const Pose& a, const Pose& b) { return a.dist > b.dist; });
  return poses;
}

bool CameraRenderer::Impl::project(double X, double Y, double Z, int* u, int* v) const {
  const Vec3d q{X - C[0], Y - C[1], Z - C[2]};
  const double pc0 = R[0][0] * q[0] + R[1][0] * q[1] + R[2][0] * q[2];
  const double pc1 = R[0][1] * q[0] + R[1][1] * q[1] + R[2][1] * q[2];
  const double pc2 = R[0][2] * q[0] + R[1][2] * q[1] + R[2][2] * q[2];
  if (pc2 <= 0.1) return false;
  *u = static_cast<int>(cam.cx_px + cam.fx_px * pc0 / pc2);
  *v = static_cast<int>(cam.cy_px + cam.fy_px * pc1 / pc2);
  return true;
}

void CameraRenderer::Impl::draw_background(double t, double sun_f) {
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  const bool clouds = sky == 1;
  for (std::size_t k = 0; k < n; ++k) {
    double s = sun_f;
    if (clouds) {
      const double xx = (world_x[k] - wind * t) * 10.0;
      const auto ix = static_cast<std::int64_t>(std::floor(xx));
      const std::size_t i0 = static_cast<std::size_t>(((ix % 4096) + 4096) % 4096);
      s *= 1.0 - 0.75 * cloud_profile[i0];
    }
    F[k] = static_cast<float>(amb[k] + sun[k] * s);
  }
}

void CameraRenderer::Impl::draw_ground_shade(const Pose& p, double sun_f) {
  const Body& b = *p.o->body;
  const double L = b.length_m, hw = std::max(0.2, 0.5 * b.width_m);
  // Screen bbox of the ground region that can be shadowed or occluded: the footprint and the
  // body's box projected onto the ground along the sun direction.
  int u0 = W, u1 = -1, v0 = H, v1 = -1;
  const double lx0 = -p.sh, ly0 = p.ch;
  const bool sun_up = sun_dir[2] > 0.05 && sun_f > 0.05;
  for (int cx = 0; cx < 2; ++cx)
    for (int cy = -1; cy <= 1; cy += 2)
      for (int cz = 0; cz < 2; ++cz) {
        const double bu = cx ? L + 0.1 : -0.1;
        double X = p.xf - bu * p.ch + cy * (hw + 0.1) * lx0, Y = p.yc - bu * p.sh + cy * (hw + 0.1) * ly0;
        const double Zc = cz ? b.height_m : 0.0;
        if (cz && !sun_up) continue;
        if (cz) {
          X -= Zc / sun_dir[2] * sun_dir[0];
          Y -= Zc / sun_dir[2] * sun_dir[1];
        }
        int uu = 0, vv = 0;
        if (!project(X, Y, 0.0, &uu, &vv)) {
          u0 = 0;
          u1 = W - 1;
          v0 = 0;
          v1 = H - 1;
          continue;
        }
        u0 = std::min(u0, uu);
        u1 = std::max(u1, uu);
        v0 = std::min(v0, vv);
        v1 = std::max(v1, vv);
      }
  u0 = std::max(0, u0);
  v0 = std::max(0, v0);
  u1 = std::min(W - 1, u1);
  v1 = std::min(H - 1, v1);
  const double lx = -p.sh, ly = p.ch;
  const double sl = lx * sun_dir[0] + ly * sun_dir[1];
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      const float gxv = gx[k];
      if (!(gxv == gxv)) continue;
      const double Gx = gxv, Gy = gy[k], Gz = gz[k];
      // Body coordinates of the ground point.
      const double rx = Gx - p.xf, ry = Gy - p.yc;
      const double bu = -(rx * p.ch + ry * p.sh), bv = rx * lx + ry * ly;
      double a_occ = 1.0, shadow = 0.0;
      if (bu > -0.1 && bu < L + 0.1 && std::fabs(bv) < hw + 0.1) a_occ = 0.45;
      if (sun_f > 0.05 && std::fabs(sl) > 1e-4) {
        // Along the sun ray to the body's centre plane (v = 0).
        const double lam = -bv / sl;
        if (lam > 0.0) {
          const double X = Gx + lam * sun_dir[0], Y = Gy + lam * sun_dir[1], Z = Gz + lam * sun_dir[2];
          const double su = -((X - p.xf) * p.ch + (Y - p.yc) * p.sh);
          float g;
          int c;
          if (Z > 0 && p.tx->side(su, Z, &g, &c)) shadow = 1.0;
        }
      }
      if (a_occ < 1.0 || shadow > 0.0) {
        double s = sun_f;
        F[k] = static_cast<float>(amb[k] * a_occ + sun[k] * s * (1.0 - shadow) * (a_occ < 1.0 ? 0.3 : 1.0));
      }
    }
  }
}

double CameraRenderer::Impl::wheel_gray(const Pose& p, const ObjTex::Wheel& wh, std::size_t wheel, double us,
                                        double Z) const {
  const double a = us - wh.u, cc = Z - wh.w;
  const double rr = std::sqrt(a * a + cc * cc);
  if (rr >= wh.rim) return 30.0 + 8.0 * ((rr - wh.rim) / (wh.R - wh.rim));  // the tyre
  // Rotating spokes: rolling angle = distance / R.
  const std::size_t wi = std::min<std::size_t>(wheel, 7);
  const double xr = a * p.wc[wi] - cc * p.ws[wi];
  const double cosang = rr > 1e-4 ? xr / rr : 1.0;
  const double sp = cheb(wh.spokes, cosang);
  return (rr < 0.2 * wh.R) ? wh.rim_gray * 0.7 : wh.rim_gray * (sp > 0.3 ? 1.0 : 0.35) * (0.85 + 0.15 * (rr / wh.rim));
}

void CameraRenderer::Impl::draw_body(const Pose& p, double sun_f) {
  const Body& b = *p.o->body;
  const double L = b.length_m, Hh = b.height_m;
  const double lx = -p.sh, ly = p.ch;
  const double hw_side = std::max(0.05, 0.5 * b.width_m) * (p.o->pedestrian ? 0.3 : 1.0);
  // Plane: point Q = P0 + sigma hw left, normal sigma left.
  const double Qx = p.xf + p.sigma * hw_side * lx, Qy = p.yc + p.sigma * hw_side * ly;
  BodyPlane bp;
  bp.nx = p.sigma * lx;
  bp.ny = p.sigma * ly;
  bp.nq = bp.nx * (Qx - C[0]) + bp.ny * (Qy - C[1]);
  // Screen bbox of the body's box.
  int u0 = W, u1 = -1, v0 = H, v1 = -1;
  const double hwm = b.half_width_max_m;
  for (int cx = 0; cx < 2; ++cx)
    for (int cy = -1; cy <= 1; cy += 2)
      for (int cz = 0; cz < 2; ++cz) {
        const double bu = cx ? L : 0.0;
        const double X = p.xf - bu * p.ch + cy * hwm * lx, Y = p.yc - bu * p.sh + cy * hwm * ly, Z = cz ? Hh : 0.0;
        int uu = 0, vv = 0;
        if (!project(X, Y, Z, &uu, &vv)) continue;
        u0 = std::min(u0, uu);
        u1 = std::max(u1, uu);
        v0 = std::min(v0, vv);
        v1 = std::max(v1, vv);
      }
  u0 = std::max(0, u0 - 2);
  v0 = std::max(0, v0 - 2);
  u1 = std::min(W - 1, u1 + 2);
  v1 = std::min(H - 1, v1 + 2);
  if (u0 > u1 || v0 > v1) return;
  bp.blur = p.speed * cam.exposure_s;
  bp.side_light = e_amb * 0.9 + e_sun * sun_f * std::max(0.0, bp.nx * sun_dir[0] + bp.ny * sun_dir[1]);
  bp.roof_light = e_amb + e_sun * sun_f * std::max(0.0, sun_dir[2]);
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      draw_body_pixel(p, bp, k);
    }
  }
}

void CameraRenderer::Impl::draw_body_pixel(const Pose& p, const BodyPlane& bp, std::size_t k) {
  const ObjTex& tx = *p.tx;
  const double Hh = p.o->body->height_m;
  const Vec3d& d = dir[k];
  const double den = bp.nx * d[0] + bp.ny * d[1];
  if (std::fabs(den) < 1e-9) return;
  const double tt = bp.nq / den;
  if (tt <= 0) return;
  const double X = C[0] + tt * d[0], Y = C[1] + tt * d[1], Z = C[2] + tt * d[2];
  const double bu = -((X - p.xf) * p.ch + (Y - p.yc) * p.sh);
  double acc = 0.0;
  int hits = 0;
  const double bg = F[k];
  for (int j = -1; j <= 1; ++j) {
    const double us = bu + j * 0.5 * bp.blur;
    float g;
    int c;
    if (Z > 0 && Z < Hh + 0.02 && tx.side(us, Z, &g, &c)) {
      double val = g;
      if (c >= 2) {
        const std::size_t wheel = static_cast<std::size_t>(c - 2);
        val = wheel_gray(p, tx.wheels[wheel], wheel, us, Z);
      }
      acc += val / 255.0 * bp.side_light;
      ++hits;
    } else {
      acc += bg;
    }
  }
  if (hits > 0) {
    F[k] = static_cast<float>(acc / 3.0);
    return;
  }
  if (d[2] < 0.0 && Z > 0.0) draw_roof_pixel(p, bp, k, tt, Z);
}

void CameraRenderer::Impl::draw_roof_pixel(const Pose& p, const BodyPlane& bp, std::size_t k, double tt, double Z) {
  // Above the side silhouette: march over the top height map (roof, hood, bed, cargo).
  const ObjTex& tx = *p.tx;
  const double Hh = p.o->body->height_m, hwm = p.o->body->half_width_max_m;
  const double lx = -p.sh, ly = p.ch;
  const Vec3d& d = dir[k];
  const double hz = std::sqrt(d[0] * d[0] + d[1] * d[1]);
  if (hz < 1e-6) return;
  double t_r = tt;
  if (Z > Hh) t_r = (Hh - C[2]) / d[2];
  {
    // Skip rays that are still above the body where they leave its far side.
    const double den_far = bp.nx * d[0] + bp.ny * d[1];
    const double t_far = (bp.nq - 2.0 * hwm * (bp.nx * bp.nx + bp.ny * bp.ny)) / den_far;
    if (C[2] + t_far * d[2] > Hh) return;
  }
  const double step = 0.03 / hz;
  for (int it = 0; it < 200; ++it, t_r += step) {
    const double Xr = C[0] + t_r * d[0], Yr = C[1] + t_r * d[1], Zr = C[2] + t_r * d[2];
    if (Zr < 0.0) break;
    const double rv = (Xr - p.xf) * lx + (Yr - p.yc) * ly;
    if (p.sigma * rv < -hwm - 0.05) break;
    const double ru = -((Xr - p.xf) * p.ch + (Yr - p.yc) * p.sh);
    float h, g2;
    if (!tx.top(ru, rv, &h, &g2)) continue;
    if (Zr <= h) {
      // Only a crossing from above is a top surface (roof, hood, bed, or a steep front
      // face seen obliquely); a ray that starts under the body is not.
      if (it > 0) F[k] = static_cast<float>(g2 / 255.0 * bp.roof_light);
      break;
    }
  }
}

void CameraRenderer::Impl::expose(double t, std::uint32_t index, std::uint8_t* out) {
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  double mean = 0.0;
  for (std::size_t k = 0; k < n; k += 7) mean += F[k];
  mean /= static_cast<double>((n + 6) / 7);
  const double target = 0.45;
  const double dt = last_t < 0 ? 1.0 : std::min(1.0, t - last_t);
  last_t = t;
  const double want = target / std::max(0.02, mean);
  // Auto-exposure with a ~0.8 s time constant (a sudden change shows before it adapts).
  ae_gain *= dm::pow(std::clamp(want / ae_gain, 0.25, 4.0), std::min(1.0, dt / 0.8));
  ae_gain = std::clamp(ae_gain, 0.3, 4.0);
  const double gain = ae_gain * 255.0;
  Rng fr(derive_seed(seed, 77, index));
  const std::size_t mask = noise.size() - 1;
  for (int v = 0; v < H; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    std::size_t off = static_cast<std::size_t>(fr.next() & mask);
    for (int u = 0; u < W; ++u) {
      const std::size_t k = row + static_cast<std::size_t>(u);
      const float l = F[k - (u > 0 ? 1 : 0)], c = F[k], rgt = F[k + (u + 1 < W ? 1 : 0)];
      double val = (0.25 * l + 0.5 * c + 0.25 * rgt) * gain;
      // Soft knee towards white.
      if (val > 200.0) val = 200.0 + 55.0 * (1.0 - dm::exp(-(val - 200.0) / 55.0));
      // Shot + read noise: sigma = 1.3 + 0.12 sqrt(level) (table), plus fixed-pattern noise.
      const int li = val <= 0.0 ? 0 : (val >= 255.0 ? 255 : static_cast<int>(val));
      val += sigma_lut[static_cast<std::size_t>(li)] * noise[(off + static_cast<std::size_t>(u)) & mask] + fpn[k];
      const int q = val <= 0.0 ? 0 : static_cast<int>(val + 0.5);
      out[k] = static_cast<std::uint8_t>(q > 255 ? 255 : q);
    }
  }
}

void CameraRenderer::render(double t, std::uint32_t index, const std::vector<const SimObject*>& objects,
                            std::uint8_t* out) {
  Impl& m = *impl_;
  const double sun_f = m.sun_factor(t) * (1.0 + 0.05 * dm::sin(dm::kTwoPi * t / 300.0 + m.slow_phase));
  const std::vector<Impl::Pose> poses = m.poses_at(t, objects);  // far to near
  // 1. Static background with moving cloud shadows, vehicle shadows and occlusion under bodies.
  m.draw_background(t, sun_f);
  for (const Impl::Pose& p : poses) m.draw_ground_shade(p, sun_f);
  // 2. Bodies: side texture on the camera-facing side plane, roof from above, motion blur.
  for (const Impl::Pose& p : poses) m.draw_body(p, sun_f);
  // 3. Exposure, analog bandwidth blur, noise and quantisation.
  m.expose(t, index, out);
}

}  // namespace avc::sim
