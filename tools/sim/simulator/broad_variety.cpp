// The broad shape variety (`--variety broad`, docs/simulator.md, "Broad variety"): the wide
// variety plus further body-shape parameters for the classes a model trained on our shapes
// confuses on another generator's (issue 10: vans for trucks and jeeps, hatchbacks for SUVs,
// buses and trucks), and a wider installation draw. Every draw comes from the broad stream
// (Wide::broad), so the default and wide streams, and their output bytes, are untouched; every
// drawn vehicle stays inside its class's ranges (make_vehicle redraws otherwise; the ranges
// below are clamped to keep redraws rare: sim_geometry_test).
#include <algorithm>

#include "session.hpp"
#include "vehicle_parts.hpp"

namespace avc::sim::parts {
namespace {

double u(Rng& r, double a, double b) { return r.uniform(a, b); }

/// Height within the class maximum (1 cm below it); beltline and cowl kept below the roof.
void set_height(int cls, CarGeom* g, double H) {
  g->H = std::min(H, class_spec(cls).height[1] - 0.01);
  g->belt_h = std::min(g->belt_h, g->H - 0.36);
  g->cowl_h = std::min(g->cowl_h, g->H - 0.45);
}

/// Keeps at least 0.6 m of flat roof (as vary_car).
void keep_roof(CarGeom* g) {
  const double over = g->u_start + g->hood_len + g->ws_len + 0.6 - g->roof_end;
  if (over > 0.0) {
    const double f = 1.0 - over / (g->hood_len + g->ws_len);
    g->hood_len *= f;
    g->ws_len *= f;
  }
}

}  // namespace

void broaden_car(int cls, CarGeom* g, Wide* wide) {
  if (wide == nullptr || wide->broad == nullptr) return;
  Rng& r = *wide->broad;
  const ClassSpec& spec = class_spec(cls);
  switch (static_cast<VehicleClass>(cls)) {
    case VehicleClass::Hatchback:
      // Tall and raised hatchbacks (Honda Jazz 1.53-1.55 m, Kia Soul 1.60, Dacia Sandero
      // Stepway: clearance 0.17-0.19 m): height x 1.00-1.08, clearance + 0-5 cm, a more upright
      // tailgate (rear-window run x 0.7-1.0) and a taller tail.
      set_height(cls, g, g->H * u(r, 1.0, 1.08));
      g->cl = std::min(g->cl + u(r, 0.0, 0.05), spec.clearance[1] - 0.01);
      if (g->rear != Rear::Box) {
        const double d = g->rear_glass_run * (u(r, 0.7, 1.0) - 1.0);
        g->rear_glass_run += d;
        g->roof_end -= d;
      }
      g->tail_h += u(r, 0.0, 0.08);
      break;
    case VehicleClass::Suv:
      // Low crossovers to tall SUVs (Toyota C-HR 1.56 m, VW T-Roc 1.57, Land Cruiser 1.95):
      // height x 0.94-1.05, clearance 0.16-0.23 m, bonnet x 0.85-1.15, tail height +- 8 cm.
      set_height(cls, g, std::max(g->H * u(r, 0.94, 1.05), spec.height[0] + 0.01));
      g->cl = u(r, 0.16, 0.23);
      g->hood_len *= u(r, 0.85, 1.15);
      g->tail_h += u(r, -0.08, 0.08);
      break;
    case VehicleClass::Van:
      // Cab-forward to long-bonnet vans (VW Transporter T6 bonnet ~0.8 m, Mercedes Sprinter ~1.0,
      // Renault Trafic ~0.7): bonnet 0.35-1.15 m, windscreen run x 0.8-1.3, height x 0.95-1.06,
      // front corner rounding x 0.7-1.4.
      g->hood_len = u(r, 0.35, 1.15);
      g->ws_len *= u(r, 0.8, 1.3);
      set_height(cls, g, std::max(g->H * u(r, 0.95, 1.06), spec.height[0] + 0.01));
      g->round_f *= u(r, 0.7, 1.4);
      break;
    default:
      return;
  }
  keep_roof(g);
}

void broaden_truck(Wide* wide, double* cab_h, double* body_gap, double* Hb) {
  if (wide == nullptr || wide->broad == nullptr) return;
  Rng& r = *wide->broad;
  // Cab height x 0.95-1.08 (day cab to high-roof sleeper), the gap from cab to body + 0-0.35 m,
  // and in 30 % a body flush with the cab roof (a Luton-style box over the cab line, +0-0.15 m).
  *cab_h *= u(r, 0.95, 1.08);
  *body_gap += u(r, 0.0, 0.35);
  if (r.chance(0.3)) *Hb = std::max(2.10, std::min(*Hb, *cab_h + u(r, 0.0, 0.15)));
}

void broaden_bus(Wide* wide, bool mini, double* belt, double* fo, double* cl) {
  if (wide == nullptr || wide->broad == nullptr) return;
  Rng& r = *wide->broad;
  // Beltline 0.95-1.75 m on full-size buses (low-floor city buses to coaches), front overhang
  // x 0.9-1.1, clearance 0.19-0.33 m (EU 97/27/EC buses; class range 0.18-0.34).
  if (!mini) *belt = u(r, 0.95, 1.75);
  *fo *= u(r, 0.9, 1.1);
  *cl = u(r, 0.19, 0.33);
}

}  // namespace avc::sim::parts

namespace avc::sim {

void draw_broad_installation(SessionConfig* cfg, Rng& r) {
  draw_installation(cfg, r);  // the wide variety's draw, then wider survey error and noise
  ScannerConfig& s = cfg->scanner;
  s.height_m += r.uniform(-0.15, 0.15);  // nominal +- 0.3 m in all
  MountError& e = cfg->mount_error;
  e.roll_deg = r.truncated(0.0, 0.6, -2.0, 2.0);
  e.pitch_deg = r.truncated(0.0, 0.6, -2.0, 2.0);
  e.yaw_deg = r.truncated(0.0, 0.6, -2.0, 2.0);
  s.noise_sigma_mm = r.uniform(3.5, 10.0);  // up to 2/3 of the data sheet's +-15 mm typical
  s.extra_dropout = r.uniform(0.0, 0.10);
}

}  // namespace avc::sim
