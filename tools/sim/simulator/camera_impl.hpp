// The camera renderer's state (camera.hpp is the interface): the static scene's per-pixel terms,
// the light, the per-body textures, and the steps of one frame. camera.cpp renders frames;
// camera_static.cpp builds the static scene once; camera_texture.cpp makes the textures.
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "camera.hpp"
#include "camera_texture.hpp"

namespace avc::sim {

using camtex::build_texture;
using camtex::cheb;
using camtex::clamp01;
using camtex::fbm;
using camtex::hash01;
using camtex::ObjTex;
using camtex::vnoise;

struct CameraRenderer::Impl {
  CameraConfig cam;
  LaneConfig lane;
  ScannerConfig sc;
  std::uint64_t seed = 1;
  int W = 640, H = 320;
  Mat3 R{};
  Vec3d C{};
  std::vector<Vec3d> dir;
  std::vector<float> amb, sun;    // static light terms (albedo x irradiance, 0..1 scale)
  std::vector<float> gx, gy, gz;  // ground hit per pixel (NaN if not the ground)
  std::vector<float> world_x;     // lane x of the static hit (cloud shadow lookup)
  std::vector<float> fpn;
  std::vector<float> noise;
  std::vector<double> sigma_lut;
  std::vector<float> F, G;  // frame buffers
  Vec3d sun_dir{0, 0, 1};
  double e_sun = 0.65, e_amb = 0.35;
  int sky = 0;  // 0 sunny, 1 partly cloudy, 2 overcast
  // Illumination events.
  Rng ev_rng{1};
  double ev_t = 0.0;  // start of the next cloud event
  double ev_dur = 0.0, ev_ramp = 0.5, ev_depth = 0.0, ev_start = -1e9;
  std::vector<float> cloud_profile;  // 1D moving cloud-shadow profile along x
  double wind = 1.5;
  double ae_gain = 1.0;
  double last_t = -1.0;
  double slow_phase = 0.0;
  std::unordered_map<int, std::unique_ptr<ObjTex>> tex;

  /// One object's pose at the frame's time, and its texture.
  struct Pose {
    const SimObject* o;
    const ObjTex* tx;
    double xf, yc, ch, sh, sigma, dist, speed, travelled;
    double wc[8], ws[8];  // cos / sin of each wheel's rolling angle
  };
  /// The camera-facing side plane of one body in this frame, and its light.
  struct BodyPlane {
    double nx = 0, ny = 0, nq = 0;  // plane normal (lane x, y) and its offset from the camera
    double blur = 0;                // motion blur along the body (m)
    double side_light = 0, roof_light = 0;
  };

  double sun_factor(double t);
  /// The scanner's pole and housing, camera-only furniture behind the near kerb.
  struct Furniture {
    double pole_y = 0, pole_r = 0, pole_top = 0;
  };
  void build_static();
  /// A nearer hit of ray d on the pole or the scanner's housing replaces (*t_hit, *m).
  void cast_furniture(const Vec3d& d, const Furniture& f, double* t_hit, Material* m) const;
  /// Albedo and normal of static surface m at P (pixel k: road and kerb hits are kept for shadows).
  double surface_albedo(Material m, const Vec3d& P, std::uint32_t sd, double posters_seed, std::size_t k,
                        Vec3d* normal);
  /// The sun's share at P with normal nrm: static shadows of the back wall, the pole, tree canopies.
  double direct_light(const Vec3d& P, const Vec3d& nrm, const Furniture& f, std::uint32_t sd, bool tree_shadows) const;
  void build_tables();  // noise level table, Gaussian noise, cloud-shadow profile
  /// The objects' poses at time t, sorted far to near (the drawing order); builds textures on first sight.
  std::vector<Pose> poses_at(double t, const std::vector<const SimObject*>& objects);
  /// Lane point (X, Y, Z) to pixel (u, v); false when it is not in front of the camera.
  bool project(double X, double Y, double Z, int* u, int* v) const;
  void draw_background(double t, double sun_f);         // ambient + sun, moving cloud shadows
  void draw_ground_shade(const Pose& p, double sun_f);  // the body's shadow and the dark under it
  void draw_body(const Pose& p, double sun_f);          // side texture and roof, motion blurred
  void draw_body_pixel(const Pose& p, const BodyPlane& bp, std::size_t k);
  void draw_roof_pixel(const Pose& p, const BodyPlane& bp, std::size_t k, double tt, double Z);
  double wheel_gray(const Pose& p, const ObjTex::Wheel& wh, std::size_t wheel, double us, double Z) const;
  void expose(double t, std::uint32_t index, std::uint8_t* out);  // auto-exposure, blur, noise, 8 bits
};

}  // namespace avc::sim
