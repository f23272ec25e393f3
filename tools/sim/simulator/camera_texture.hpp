// The camera renderer's procedural noise and per-body textures (camera.cpp renders with them):
// deterministic (integer hashing, det_math), so a seed gives the same frames on every machine.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "body.hpp"

namespace avc::sim::camtex {

/// Integer hash of a lattice point and a seed.
inline std::uint32_t hash3(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B185EBCA87ull ^
                    static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^ (seed * 0x165667B19E3779F9ull);
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<std::uint32_t>(h);
}
/// hash3 as a number in [0, 1).
inline double hash01(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  return (hash3(x, y, seed) >> 8) * (1.0 / 16777216.0);
}
/// Bilinear value noise in [0, 1) with smooth interpolation.
double vnoise(double x, double y, std::uint32_t seed);
/// `oct` octaves of vnoise, ~[0, 1).
double fbm(double x, double y, std::uint32_t seed, int oct);
inline double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
/// Chebyshev T_n(c) = cos(n acos c).
double cheb(int n, double c);

// Texture of one body: orthographic side view from +v and top view.
struct ObjTex {
  double du = 0.01, dw = 0.01;
  int nu = 0, nw = 0;
  std::vector<float> gray;         // albedo x 255, side view
  std::vector<std::uint8_t> code;  // 0 empty, 1 body, 2+k wheel k
  double dtu = 0.02, dtv = 0.02;
  int tnu = 0, tnv = 0;
  double v_min = 0.0;
  std::vector<float> top_h;  // NaN: no surface
  std::vector<float> top_gray;
  struct Wheel {
    double u, w, R, rim;
    int spokes;
    double rim_gray;
  };
  std::vector<Wheel> wheels;
  double half_w = 1.0;
  double height = 1.5;
  bool valid = false;

  bool side(double u, double w, float* g, int* c) const {
    const int iu = static_cast<int>(u / du), iw = static_cast<int>(w / dw);
    if (u < 0 || w < 0 || iu >= nu || iw >= nw) return false;
    const std::size_t k = static_cast<std::size_t>(iw) * static_cast<std::size_t>(nu) + static_cast<std::size_t>(iu);
    if (code[k] == 0) return false;
    *g = gray[k];
    *c = code[k];
    return true;
  }
  bool top(double u, double v, float* h, float* g) const {
    const int iu = static_cast<int>(u / dtu), iv = static_cast<int>((v - v_min) / dtv);
    if (u < 0 || v < v_min || iu >= tnu || iv >= tnv) return false;
    const std::size_t k = static_cast<std::size_t>(iv) * static_cast<std::size_t>(tnu) + static_cast<std::size_t>(iu);
    if (!(top_h[k] == top_h[k])) return false;
    *h = top_h[k];
    *g = top_gray[k];
    return true;
  }
};

/// The grey level (albedo x 255) of material `m` at side-view point (u, w) of body `b`.
double material_gray(const Body& b, Material m, std::uint32_t seed, double u, double w);
/// The side and top textures of one body (pedestrian: cloth and skin, no wheels).
std::unique_ptr<ObjTex> build_texture(const Body& b, std::uint32_t seed, bool pedestrian);

}  // namespace avc::sim::camtex
