// Procedural noise and per-body textures for the camera renderer (camera_texture.hpp).
#include "camera_texture.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "det_math.hpp"

namespace avc::sim::camtex {

double vnoise(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0 - 2.0 * tx);
  ty = ty * ty * (3.0 - 2.0 * ty);
  const double a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
  const double c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}
double fbm(double x, double y, std::uint32_t seed, int oct) {
  double s = 0.0, amp = 0.5, f = 1.0;
  for (int i = 0; i < oct; ++i) {
    s += amp * vnoise(x * f, y * f, seed + static_cast<std::uint32_t>(i) * 101u);
    amp *= 0.5;
    f *= 2.03;
  }
  return s;  // ~[0, 1)
}

double cheb(int n, double c) {
  double t0 = 1.0, t1 = c;
  if (n == 0) return 1.0;
  for (int k = 1; k < n; ++k) {
    const double t2 = 2.0 * c * t1 - t0;
    t0 = t1;
    t1 = t2;
  }
  return t1;
}

double material_gray(const Body& b, Material m, std::uint32_t seed, double u, double w) {
  switch (m) {
    case Material::Paint: return b.paint_gray;
    case Material::Glass: return b.glass_gray;
    case Material::Tyre: return 28.0 + 6.0 * vnoise(u * 40, w * 40, seed);
    case Material::Rim: return b.rim_gray;
    case Material::Trim: return b.trim_gray;
    case Material::Chrome: return 200.0 + 30.0 * vnoise(u * 10, w * 25, seed);
    case Material::Lamp: return 190.0;
    case Material::Interior: return 38.0;
    case Material::Cloth: return b.cloth_gray;
    case Material::Skin: return 150.0;
    case Material::Cargo: return b.cargo_gray * (0.8 + 0.4 * vnoise(u * 3, w * 30, seed + 7));
    case Material::Metal: return b.metal_gray;
    default: return 120.0;
  }
}

std::unique_ptr<ObjTex> build_texture(const Body& b, std::uint32_t seed, bool pedestrian) {
  auto t = std::make_unique<ObjTex>();
  const double L = b.length_m, H = b.height_m + 0.02;
  t->du = t->dw = (L > 7.5) ? 0.02 : 0.01;
  t->nu = static_cast<int>(L / t->du) + 2;
  t->nw = static_cast<int>(H / t->dw) + 2;
  const std::size_t n = static_cast<std::size_t>(t->nu) * static_cast<std::size_t>(t->nw);
  t->gray.assign(n, 0.0f);
  t->code.assign(n, 0);
  std::vector<float> depth(n, 0.0f);
  std::vector<std::uint8_t> mat(n, 0);
  std::vector<std::uint8_t> behind(n, 0);  // interior visible through glass
  Section s, si;
  for (int iu = 0; iu < t->nu; ++iu) {
    const double u = (iu + 0.5) * t->du;
    body_section(b, u, false, &s);
    body_section(b, u, true, &si);
    for (int iw = 0; iw < t->nw; ++iw) {
      const double w = (iw + 0.5) * t->dw;
      double v;
      Material m;
      if (!side_probe(b, s, u, w, &v, &m)) continue;
      const std::size_t k =
          static_cast<std::size_t>(iw) * static_cast<std::size_t>(t->nu) + static_cast<std::size_t>(iu);
      t->code[k] = 1;
      depth[k] = static_cast<float>(v);
      mat[k] = static_cast<std::uint8_t>(m);
      if (m == Material::Glass) {
        double vi;
        Material mi;
        if (side_probe(b, si, u, w, &vi, &mi) && mi != Material::Glass) behind[k] = static_cast<std::uint8_t>(mi) + 1;
      }
    }
  }
  // Wheels.
  if (!pedestrian) {
    for (double ua : b.axle_u) {
      ObjTex::Wheel wh{ua, b.wheel_radius_m, b.wheel_radius_m, 0.62 * b.wheel_radius_m, b.rim_spokes, b.rim_gray};
      for (const Part& p : b.parts)
        if (p.kind == PartKind::Wheel && std::fabs(p.cu - ua) < 1e-6) {
          wh.R = p.ru;
          wh.w = p.cw;
          wh.rim = p.rv;
        }
      t->wheels.push_back(wh);
    }
  }
  // Shading and details. col_depth: the outermost side surface of each column.
  std::vector<float> col_depth(static_cast<std::size_t>(t->nu), -1e9f);
  for (int iu = 0; iu < t->nu; ++iu)
    for (int iw = 0; iw < t->nw; ++iw) {
      const std::size_t k =
          static_cast<std::size_t>(iw) * static_cast<std::size_t>(t->nu) + static_cast<std::size_t>(iu);
      if (t->code[k])
        col_depth[static_cast<std::size_t>(iu)] = std::max(col_depth[static_cast<std::size_t>(iu)], depth[k]);
    }
  const std::uint32_t sd = seed;
  double belt = 0.0;
  int belt_n = 0;
  for (const Part& p : b.parts)
    if (p.kind == PartKind::Shell && !p.shell.belt.empty()) {
      belt += p.shell.belt.eval(0.5 * (p.u0 + p.u1));
      ++belt_n;
    }
  belt = belt_n ? belt / belt_n : 0.9;
  std::vector<double> door_lines;
  for (const Part& p : b.parts)
    if (p.kind == PartKind::Shell)
      for (const auto& win : p.shell.side_windows) {
        door_lines.push_back(win.first - 0.02);
        door_lines.push_back(win.second + 0.03);
      }
  const bool decals = b.commercial_decals;
  // Lettering band: on box bodies high up, on buses / vans below the windows.
  const double decal_w0 =
      (b.length_m > 5.0 && belt < 1.2) ? belt + 0.3 + 0.6 * hash01(1, 2, sd) : 0.45 + 0.3 * hash01(1, 2, sd);
  const double decal_h = 0.15 + 0.3 * hash01(3, 4, sd);
  for (int iw = 0; iw < t->nw; ++iw) {
    for (int iu = 0; iu < t->nu; ++iu) {
      const std::size_t k =
          static_cast<std::size_t>(iw) * static_cast<std::size_t>(t->nu) + static_cast<std::size_t>(iu);
      if (!t->code[k]) continue;
      const double u = (iu + 0.5) * t->du, w = (iw + 0.5) * t->dw;
      const Material m = static_cast<Material>(mat[k]);
      double g = material_gray(b, m, sd, u, w);
      // Surface lean from the depth gradient: faces leaning back look up at the sky.
      double dvdw = 0.0;
      if (iw + 1 < t->nw && t->code[k + static_cast<std::size_t>(t->nu)] && iw > 0 &&
          t->code[k - static_cast<std::size_t>(t->nu)])
        dvdw =
            (depth[k + static_cast<std::size_t>(t->nu)] - depth[k - static_cast<std::size_t>(t->nu)]) / (2.0 * t->dw);
      const double up = clamp01(-dvdw * 1.5);   // greenhouse / hood leaning back
      const double down = clamp01(dvdw * 1.5);  // sill tucking under
      if (m == Material::Paint || m == Material::Metal) {
        g = g * (0.82 + 0.25 * up - 0.25 * down) + 35.0 * up;
        if (m == Material::Paint) {
          // Curved door skins: the upper part mirrors the sky, the lower part the road; a soft
          // horizon highlight under the shoulder and streaky environment reflections.
          const double f = clamp01((w - 0.25) / std::max(0.2, belt - 0.25));
          g *= 0.78 + 0.3 * f;
          const double hz = (w - (belt - 0.14)) / 0.04;
          g += 28.0 * dm::exp(-hz * hz);
          g += 14.0 * (vnoise(u * 0.9, w * 7.0, sd + 29) - 0.5);
        }
        if (m == Material::Metal && decals == false && b.length_m > 5.0)
          g *= 0.92 + 0.08 * (std::fmod(u, 0.08) < 0.015 ? 0.0 : 1.0);  // box ribs
      } else if (m == Material::Glass && depth[k] < col_depth[static_cast<std::size_t>(iu)] - 0.12) {
        // Glass seen edge-on (windscreens of flat fronts, rear windows): the pillar's dark edge.
        g = 0.8 * b.glass_gray;
      } else if (m == Material::Glass) {
        const int bh = behind[k];
        double base = b.glass_gray;
        if (bh) {
          const Material mi = static_cast<Material>(bh - 1);
          base = 0.6 * base + 0.4 * (mi == Material::Skin ? 95.0 : (mi == Material::Cloth ? 0.6 * b.cloth_gray : 30.0));
        }
        // Sky reflection brighter at the top, a broad soft slanted highlight, streaks.
        const double diag = vnoise((u * 0.8 + w) * 1.2, 0.5, sd + 27);
        const double refl = 22.0 * clamp01((w - belt) / 0.5) + 35.0 * clamp01((diag - 0.55) * 4.0) +
                            8.0 * (vnoise(u * 3.0, w * 12.0, sd + 28) - 0.5);
        g = base + refl * (0.6 + 0.4 * up);
      } else if (m == Material::Cloth || m == Material::Skin) {
        g *= 0.85 + 0.3 * vnoise(u * 12, w * 12, sd + 3);
      }
      // Door gaps and handles.
      if (m == Material::Paint && !pedestrian) {
        for (double dl : door_lines)
          if (std::fabs(u - dl) < 0.006 && w > 0.3 && w < belt + 0.02) g *= 0.45;
        if (std::fabs(w - (belt - 0.09)) < 0.018)
          for (std::size_t i = 1; i < door_lines.size(); i += 2)
            if (u > door_lines[i] - 0.2 && u < door_lines[i] - 0.07) g = g * 0.6 + 20.0;
      }
      // Commercial lettering: blocks of glyphs in a band.
      if (decals && (m == Material::Metal || (m == Material::Paint && w < belt - 0.05)) && w > decal_w0 &&
          w < decal_w0 + decal_h) {
        const double gu = u * 8.0;
        const auto col = static_cast<std::int64_t>(std::floor(gu));
        const double row = (w - decal_w0) / decal_h;
        if (hash01(col, 0, sd + 11) < 0.7 && row > 0.15 && row < 0.85 &&
            hash01(col, static_cast<std::int64_t>(row * 4), sd + 13) < 0.75 && std::fmod(gu, 1.0) < 0.75)
          g = (b.paint_gray > 128) ? 40.0 : 220.0;
      }
      // Grime near the bottom and random texture (KLT corners everywhere).
      if (w < 0.35) g *= 0.8 + 0.2 * clamp01(w / 0.35);
      g += 10.0 * (fbm(u * 6.0, w * 6.0, sd + 17, 3) - 0.5) + 7.0 * (hash01(iu, iw, sd + 19) - 0.5);
      // Wheels (rendered with rotation later).
      for (std::size_t wi = 0; wi < t->wheels.size(); ++wi) {
        const ObjTex::Wheel& wh = t->wheels[wi];
        const double a = u - wh.u, c = w - wh.w;
        if (a * a + c * c <= wh.R * wh.R && (m == Material::Tyre || m == Material::Rim)) {
          t->code[k] = static_cast<std::uint8_t>(2 + wi);
        }
      }
      // Arch shadow: dark just above the tyre.
      for (const ObjTex::Wheel& wh : t->wheels) {
        const double a = u - wh.u, c = w - wh.w;
        const double rr = std::sqrt(a * a + c * c);
        if (rr > wh.R && rr < wh.R + 0.06 && c > 0 && m != Material::Tyre) g *= 0.55 + 0.45 * (rr - wh.R) / 0.06;
      }
      t->gray[k] = static_cast<float>(std::clamp(g, 4.0, 250.0));
    }
  }
  // Top view.
  t->half_w = 0.5 * b.width_m;
  t->height = b.height_m;
  t->v_min = -b.half_width_max_m;
  t->tnu = static_cast<int>(L / t->dtu) + 2;
  t->tnv = static_cast<int>(2.0 * b.half_width_max_m / t->dtv) + 2;
  const std::size_t nt = static_cast<std::size_t>(t->tnu) * static_cast<std::size_t>(t->tnv);
  t->top_h.assign(nt, std::nanf(""));
  t->top_gray.assign(nt, 0.0f);
  for (int iu = 0; iu < t->tnu; ++iu) {
    const double u = (iu + 0.5) * t->dtu;
    body_section(b, u, false, &s);
    for (int iv = 0; iv < t->tnv; ++iv) {
      const double v = t->v_min + (iv + 0.5) * t->dtv;
      double w;
      Material m;
      if (!top_probe(b, s, u, v, &w, &m)) continue;
      const std::size_t k =
          static_cast<std::size_t>(iv) * static_cast<std::size_t>(t->tnu) + static_cast<std::size_t>(iu);
      t->top_h[k] = static_cast<float>(w);
      double g = material_gray(b, m, sd, u, v);
      if (m == Material::Paint || m == Material::Metal) g = g * 0.92 + 15.0;  // sky reflection
      if (m == Material::Glass) g = b.glass_gray + 35.0;
      g += 8.0 * (fbm(u * 5.0, v * 5.0, sd + 23, 3) - 0.5);
      t->top_gray[k] = static_cast<float>(std::clamp(g, 4.0, 250.0));
    }
  }
  t->valid = true;
  return t;
}

}  // namespace avc::sim::camtex
