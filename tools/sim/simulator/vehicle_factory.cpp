#include "vehicle_factory.hpp"

#include "vehicle_parts.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace avc::sim {

namespace {

using namespace parts;

// ---------------------------------------------------------------------------------------------
// Class ranges (overall dimensions, metres). Union of the subtypes drawn below; the sources of
// every subtype range are listed in docs/simulator.md ("Vehicle dimensions").
constexpr ClassSpec kSpecs[9] = {
    //  name        length         width          height         wheelbase      clearance
    {"bike", {1.60, 2.40}, {0.45, 0.98}, {1.40, 1.98}, {0.95, 1.50}, {0.12, 0.60}},
    {"bus", {6.50, 13.50}, {2.00, 2.55}, {2.55, 3.85}, {3.40, 7.20}, {0.18, 0.34}},
    {"truck", {4.80, 12.00}, {1.80, 2.55}, {2.10, 4.00}, {2.50, 6.80}, {0.18, 0.42}},
    {"jeep", {3.25, 4.95}, {1.55, 1.96}, {1.65, 2.02}, {2.00, 2.95}, {0.19, 0.30}},
    {"van", {3.90, 7.00}, {1.60, 2.10}, {1.75, 2.85}, {2.50, 4.35}, {0.14, 0.21}},
    {"hatchback", {3.45, 4.95}, {1.58, 1.87}, {1.40, 1.66}, {2.30, 2.90}, {0.12, 0.20}},
    {"pickup", {4.40, 5.65}, {1.66, 1.96}, {1.50, 1.98}, {2.70, 3.35}, {0.15, 0.26}},
    {"sedan", {4.10, 5.10}, {1.64, 1.91}, {1.39, 1.57}, {2.45, 2.97}, {0.12, 0.18}},
    {"suv", {4.10, 5.25}, {1.75, 2.06}, {1.56, 1.98}, {2.55, 3.06}, {0.16, 0.24}},
};

// Post-processing common to all classes: bounds and the clearance definition.
void finish(Vehicle& v) {
  Body& b = v.body;
  b.length_m = 0.0;
  b.height_m = 0.0;
  b.width_m = 0.0;
  double umax = 0.0, hmax = 0.0, vmax_w = 0.0, vmax = 0.0;
  Section s;
  for (const Part& p : b.parts) {
    double pu1 = p.u1;
    if (p.kind == PartKind::Ellipsoid || p.kind == PartKind::Wheel) pu1 = p.cu + p.ru;
    umax = std::max(umax, pu1);
  }
  for (double u = 0.0; u <= umax + 1e-9; u += 0.02) {
    for (std::size_t i = 0; i < b.parts.size(); ++i) {
      const Part& p = b.parts[i];
      if (p.interior) continue;
      Poly polys[kMaxPolysPerPart];
      const int n = part_cross_section(p, u, polys);
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < polys[k].n; ++j) {
          hmax = std::max(hmax, polys[k].w[j]);
          const double av = std::fabs(polys[k].v[j]);
          vmax = std::max(vmax, av);
          if (p.counts_width) vmax_w = std::max(vmax_w, av);
        }
      }
    }
  }
  b.length_m = umax;
  b.height_m = hmax;
  b.width_m = 2.0 * vmax_w;
  b.half_width_max_m = vmax;
  // Ground clearance: lowest exterior non-wheel point at mid-wheelbase (bikes: lowest point of
  // the frame / engine between the wheels).
  if (b.axle_u.size() >= 2) {
    const double um = 0.5 * (b.axle_u.front() + b.axle_u[1]);
    double lo = 1e9;
    for (double u = um - 0.1; u <= um + 0.1 + 1e-9; u += 0.02) {
      for (const Part& p : b.parts) {
        if (p.interior || p.kind == PartKind::Wheel) continue;
        Poly polys[kMaxPolysPerPart];
        const int n = part_cross_section(p, u, polys);
        for (int k = 0; k < n; ++k)
          for (int j = 0; j < polys[k].n; ++j) lo = std::min(lo, polys[k].w[j]);
      }
    }
    b.clearance_m = lo < 1e8 ? lo : 0.0;
  }
}

bool inside(const ClassSpec& s, const Body& b) {
  auto in = [](double x, const double r[2]) { return x >= r[0] && x <= r[1]; };
  return in(b.length_m, s.length) && in(b.width_m, s.width) && in(b.height_m, s.height) &&
         in(b.wheelbase_m, s.wheelbase) && in(b.clearance_m, s.clearance);
}

}  // namespace

const char* subtype_name(Subtype s) {
  static constexpr const char* kNames[] = {"bicycle",
                                           "bonneted_truck",
                                           "box_truck",
                                           "boxy_suv",
                                           "bus",
                                           "city_hatchback",
                                           "classic_jeep",
                                           "compact_crossover",
                                           "compact_hatchback",
                                           "compact_jeep",
                                           "compact_pickup",
                                           "compact_sedan",
                                           "coupe_suv",
                                           "curtainsider_truck",
                                           "double_cab_pickup",
                                           "dump_truck",
                                           "extended_cab_pickup",
                                           "fastback_sedan",
                                           "fullsize_sedan",
                                           "hot_hatchback",
                                           "intercity_coach",
                                           "large_motorcycle",
                                           "large_suv",
                                           "large_van",
                                           "medium_van",
                                           "microvan",
                                           "midsize_sedan",
                                           "midsize_suv",
                                           "minibus",
                                           "minibus_bonneted",
                                           "motorcycle",
                                           "offroad_jeep",
                                           "scooter",
                                           "single_cab_pickup",
                                           "small_van",
                                           "stake_truck",
                                           "station_wagon",
                                           "tanker_truck",
                                           "tipper_truck",
                                           "tractor_semitrailer",
                                           "urban_lowfloor_bus"};
  return kNames[static_cast<std::size_t>(s)];
}

const char* variety_name(Variety v) {
  return v == Variety::Broad ? "broad" : v == Variety::Wide ? "wide" : "default";
}

bool parse_variety(const char* s, Variety* out) {
  if (!std::strcmp(s, "default"))
    *out = Variety::Default;
  else if (!std::strcmp(s, "wide"))
    *out = Variety::Wide;
  else if (!std::strcmp(s, "broad"))
    *out = Variety::Broad;
  else
    return false;
  return true;
}

const ClassSpec& class_spec(int cls) { return kSpecs[cls < 0 || cls > 8 ? 0 : cls]; }

Vehicle make_vehicle(int cls, Rng& rng, int* attempts, Variety variety) {
  Vehicle v;
  for (int attempt = 0; attempt < 50; ++attempt) {
    if (attempts) *attempts = attempt + 1;
    const std::uint64_t seed = rng.next();
    Rng r(seed);
    // The wide variety draws from its own stream: the default stream stays as it was.
    Wide wide_ctx{Rng(derive_seed(seed, 0x5A1DE))};
    Rng broad_rng(derive_seed(seed, 0xB20AD));  // the broad variety's own third stream
    if (variety == Variety::Broad) wide_ctx.broad = &broad_rng;
    Wide* wide = variety != Variety::Default ? &wide_ctx : nullptr;
    switch (static_cast<VehicleClass>(cls)) {
      case VehicleClass::Bike: v = make_bike(r, wide); break;
      case VehicleClass::Bus: v = make_bus(r, wide); break;
      case VehicleClass::Truck: v = make_truck(r, wide); break;
      case VehicleClass::Jeep: v = make_jeep(r, wide); break;
      case VehicleClass::Van: v = make_van(r, wide); break;
      case VehicleClass::Hatchback: v = make_hatchback(r, wide); break;
      case VehicleClass::Pickup: v = make_pickup(r, wide); break;
      case VehicleClass::Sedan: v = make_sedan(r, wide); break;
      case VehicleClass::Suv: v = make_suv(r, wide); break;
    }
    if (v.colour.empty()) {
      const bool commercial = cls == static_cast<int>(VehicleClass::Van);
      Paint p = draw_paint(r, commercial);
      set_surfaces(v.body, p, r);
      v.colour = p.name;
    }
    // Glass: how often a beam glints back (dirt, coatings, tint) and its diffuse part.
    if (wide) {
      v.body.glass_reflect_scale = wide->u(0.5, 2.0);
      v.body.surfaces[static_cast<std::size_t>(Material::Glass)].rho = wide->u(0.02, 0.12);
    }
    v.cls = cls;
    finish(v);
    if (inside(class_spec(cls), v.body)) return v;
  }
  return v;  // (never reached in practice: tests/sim checks the acceptance rate)
}

Body make_pedestrian(Rng& r) {
  Body b;
  const double h = r.truncated(1.68, 0.09, 1.45, 1.95);
  const double sc = h / 1.7;
  Paint p{"cloth", r.uniform(0.1, 0.6), 1.0, r.uniform(30, 200)};
  set_surfaces(b, p, r);
  b.surfaces[static_cast<std::size_t>(Material::Cloth)] = Surface{r.uniform(0.1, 0.6), 1.0};
  const double hip = 0.52 * h, stride = r.uniform(0.0, 0.65) * sc;
  const double uc = 0.4;  // hip station
  // Legs in a frozen stride (one forward, one back).
  const double leg_t = 0.13 * sc;
  b.parts.push_back(limb(uc, hip, uc - 0.5 * stride, 0.05, leg_t, -0.17 * sc, -0.17 * sc + leg_t, Material::Cloth));
  b.parts.push_back(limb(uc, hip, uc + 0.5 * stride, 0.05, leg_t, 0.17 * sc - leg_t, 0.17 * sc, Material::Cloth));
  b.parts.push_back(box(uc - 0.5 * stride - 0.13, uc - 0.5 * stride + 0.1, -0.17 * sc, -0.17 * sc + leg_t, 0.0, 0.08,
                        Material::Trim));
  b.parts.push_back(
      box(uc + 0.5 * stride - 0.13, uc + 0.5 * stride + 0.1, 0.17 * sc - leg_t, 0.17 * sc, 0.0, 0.08, Material::Trim));
  const double sh = r.uniform(0.19, 0.24) * sc;
  b.parts.push_back(ellipsoid(uc, 0.0, hip + 0.28 * h * 0.5 + 0.05, 0.14 * sc, sh, 0.2 * h, Material::Cloth));
  const double head_r = 0.105 * sc;
  b.parts.push_back(ellipsoid(uc - 0.02, 0.0, h - head_r, 0.1 * sc, 0.085 * sc, head_r, Material::Skin));
  const double swing = 0.6 * stride;
  b.parts.push_back(limb(uc, 0.82 * h, uc + 0.5 * swing, hip - 0.05, 0.08, -sh - 0.08, -sh + 0.0, Material::Cloth));
  b.parts.push_back(limb(uc, 0.82 * h, uc - 0.5 * swing, hip - 0.05, 0.08, sh - 0.0, sh + 0.08, Material::Cloth));
  if (r.chance(0.3))  // backpack
    b.parts.push_back(box(uc + 0.13 * sc, uc + 0.32 * sc, -0.16, 0.16, hip + 0.1, 0.8 * h, Material::Cargo, 0.03));
  // Shift so that the front-most point is u = 0.
  double umin = 1e9;
  for (const Part& q : b.parts) {
    const double a = (q.kind == PartKind::Ellipsoid) ? q.cu - q.ru : q.u0;
    umin = std::min(umin, a);
  }
  for (Part& q : b.parts) {
    q.u0 -= umin;
    q.u1 -= umin;
    q.cu -= umin;
    for (double& x : q.pu) x -= umin;
  }
  Vehicle v;
  v.body = b;
  finish(v);
  v.body.height_m = h;
  return v.body;
}

Body make_test_box(double length_m, double width_m, double height_m, double clearance_m, double rho) {
  Body b;
  for (auto& s : b.surfaces) s = Surface{rho, 1.0};
  b.parts.push_back(box(0.0, length_m, -0.5 * width_m, 0.5 * width_m, clearance_m, height_m, Material::Paint));
  b.length_m = length_m;
  b.width_m = width_m;
  b.height_m = height_m;
  b.clearance_m = clearance_m;
  b.half_width_max_m = 0.5 * width_m;
  b.paint_gray = 200;
  return b;
}

}  // namespace avc::sim
