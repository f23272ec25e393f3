// Pickups and vans (docs/simulator.md, "Vehicle dimensions" and "Shape variety").
#include "vehicle_parts.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace avc::sim::parts {

Vehicle make_pickup(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Pickup);
  CarGeom g;
  const double t = r.uniform();
  double cab_roof = 0.95;
  bool compact = false;
  if (t < 0.25) {
    set_subtype(&v, Subtype::SingleCabPickup);  // Hilux/D-Max/Ranger single cab
    g.L = tn(r, 5.0, 0.15, 4.70, 5.35);
    g.W = tn(r, 1.78, 0.06, 1.68, 1.90);
    g.H = tn(r, 1.67, 0.05, 1.58, 1.80);
    g.wb = r.uniform(2.85, 3.10);
    cab_roof = r.uniform(0.75, 0.95);
  } else if (t < 0.4) {
    set_subtype(&v, Subtype::ExtendedCabPickup);
    g.L = tn(r, 5.2, 0.1, 5.0, 5.4);
    g.W = tn(r, 1.80, 0.05, 1.70, 1.92);
    g.H = tn(r, 1.72, 0.05, 1.62, 1.84);
    g.wb = r.uniform(3.0, 3.2);
    cab_roof = r.uniform(1.1, 1.3);
  } else if (t < 0.9) {
    set_subtype(&v, Subtype::DoubleCabPickup);  // Hilux (5.33 m), Ranger, D-Max, Frontier, L200 double cab
    g.L = tn(r, 5.32, 0.1, 5.10, 5.60);
    g.W = tn(r, 1.85, 0.04, 1.76, 1.95);
    g.H = tn(r, 1.80, 0.04, 1.70, 1.90);
    g.wb = r.uniform(3.0, 3.30);
    cab_roof = r.uniform(1.45, 1.7);
  } else {
    set_subtype(&v, Subtype::CompactPickup);  // Fiat Strada, Chevrolet Montana, VW Saveiro
    compact = true;
    g.L = tn(r, 4.55, 0.1, 4.40, 4.80);
    g.W = tn(r, 1.72, 0.04, 1.66, 1.80);
    g.H = tn(r, 1.57, 0.04, 1.50, 1.66);
    g.wb = r.uniform(2.70, 2.80);
    cab_roof = r.uniform(0.8, 1.0);
  }
  g.cl = compact ? r.uniform(0.155, 0.20) : r.uniform(0.19, 0.25);
  g.R = compact ? r.uniform(0.29, 0.32) : r.uniform(0.36, 0.40);
  g.tw = compact ? r.uniform(0.18, 0.21) : r.uniform(0.22, 0.27);
  g.fo = clampd(r.uniform(0.16, 0.19) * g.L, 0.75, 1.0);
  g.hood_len = compact ? r.uniform(0.95, 1.2) : r.uniform(1.25, 1.6);
  g.nose_h = compact ? r.uniform(0.45, 0.55) : r.uniform(0.6, 0.75);
  g.hood_front_h = compact ? r.uniform(0.7, 0.82) : r.uniform(0.95, 1.1);
  g.cowl_h = g.hood_front_h + (compact ? r.uniform(0.18, 0.26) : r.uniform(0.08, 0.16));
  g.ws_len = compact ? r.uniform(0.7, 0.9) : r.uniform(0.55, 0.8);
  const double cab_end = g.hood_len + g.ws_len + cab_roof;
  g.crown = r.uniform(0.01, 0.03);
  g.belt_h = std::min(g.cowl_h + r.uniform(-0.02, 0.05), g.H - 0.42);
  g.belt_rise = r.uniform(0.0, 0.04);
  g.tumble = compact ? r.uniform(0.3, 0.4) : r.uniform(0.18, 0.3);
  g.rear = Rear::Box;
  g.tail_h = g.cl + 0.55;
  g.rear_face_glass = true;
  g.windows = (v.kind == Subtype::DoubleCabPickup) ? 2 : 1;
  g.unpainted_bumpers = r.chance(0.4);
  g.round_f = r.uniform(0.3, 0.5);
  g.round_r = 0.05;
  g.taper_f = r.uniform(0.78, 0.9);
  g.taper_r = 0.98;
  g.bevel_top = r.uniform(0.03, 0.06);
  g.arch_gap = r.uniform(0.05, 0.08);
  // The shell is the cab; the wheels are built with it, then the bed behind it.
  const double L_total = g.L;
  if (wide) {  // bonnet, wheels and arches; the cab's glass line
    g.hood_len *= wide->u(0.9, 1.1);
    g.R *= wide->u(0.95, 1.06);
    g.arch_gap = wide->u(0.03, 0.1);
    g.belt_h = std::min(g.belt_h + wide->u(-0.05, 0.04), g.H - 0.38);
    g.tumble *= wide->u(0.8, 1.2);
    g.crown = wide->u(0.0, 0.04);
  }
  CarGeom gc = g;
  gc.L = cab_end;
  gc.roof_end = cab_end - 0.05;
  // build_car places both axles; the rear axle lies under the bed.
  build_car(v.body, gc, r);
  Part& cab = v.body.parts.back();
  // The cab's bottom line must not drop at its rear end (it continues into the bed).
  cab.shell.bottom = Profile();
  cab.shell.bottom.add(0.0, g.nose_h - 0.3);
  cab.shell.bottom.add(std::max(0.15, 0.5 * g.fo), g.cl + 0.05);
  cab.shell.bottom.add(cab_end, g.cl + 0.05);
  v.body.rear_overhang_m = L_total - g.fo - g.wb;
  const double hw = 0.5 * g.W;
  const double bed_top = compact ? r.uniform(0.88, 1.0) : r.uniform(1.05, 1.25);
  const double floor = compact ? r.uniform(0.62, 0.72) : r.uniform(0.78, 0.92);
  const double bed_bot = compact ? r.uniform(0.42, 0.5) : r.uniform(0.55, 0.7);
  const double b0 = cab_end + r.uniform(0.02, 0.06);
  const double b1 = L_total - r.uniform(0.08, 0.14);
  const double wall = r.uniform(0.04, 0.07);
  Arch ra{g.fo + g.wb, g.R, g.R + g.arch_gap, 0.0};
  Part nw = box(b0, b1, -hw, -hw + wall, bed_bot, bed_top, Material::Paint, 0.01);
  nw.arches.push_back(ra);
  Part fw = box(b0, b1, hw - wall, hw, bed_bot, bed_top, Material::Paint, 0.01);
  fw.arches.push_back(ra);
  v.body.parts.push_back(nw);
  v.body.parts.push_back(fw);
  v.body.parts.push_back(box(b0, b0 + 0.06, -hw + wall, hw - wall, floor, bed_top - 0.02, Material::Paint));
  v.body.parts.push_back(box(b0, b1, -hw + wall, hw - wall, floor - 0.05, floor, Material::Metal));
  v.body.parts.push_back(box(b1 - 0.05, b1, -hw + wall, hw - wall, bed_bot + 0.05, bed_top, Material::Paint));
  {
    const double bb0 = r.uniform(0.22, 0.3);
    const double bb1 = r.uniform(0.38, 0.45);
    const Material bm = r.chance(0.5) ? Material::Chrome : Material::Trim;
    v.body.parts.push_back(box(b1, L_total, -hw + 0.08, hw - 0.08, g.cl + bb0, g.cl + bb1, bm));
  }
  // Chassis rails and the spare wheel hung under the bed.
  v.body.parts.push_back(box(g.fo + 0.3, b1, -0.5, -0.42, g.cl + 0.02, g.cl + 0.2, Material::Metal));
  v.body.parts.push_back(box(g.fo + 0.3, b1, 0.42, 0.5, g.cl + 0.02, g.cl + 0.2, Material::Metal));
  v.body.parts.push_back(box(b1 - 0.75, b1 - 0.05, -0.35, 0.35, g.cl + 0.08, g.cl + 0.28, Material::Tyre));
  const double extra = r.uniform();
  if (extra < 0.1) {
    v.subtype += "_canopy";
    v.body.parts.push_back(box(b0 + 0.02, b1 - 0.02, -hw + 0.01, hw - 0.01, bed_top - 0.02,
                               std::min(g.H + r.uniform(-0.04, 0.05), 1.97), Material::Paint, 0.06));
  } else if (extra < 0.25) {
    if (wide) v.subtype += "_rollbar";
    const double ru0 = b0 + 0.12;
    const double top = std::min(g.H + r.uniform(-0.05, 0.06), 1.97);
    v.body.parts.push_back(box(ru0, ru0 + 0.07, -hw + 0.08, -hw + 0.14, bed_top, top, Material::Chrome));
    v.body.parts.push_back(box(ru0, ru0 + 0.07, hw - 0.14, hw - 0.08, bed_top, top, Material::Chrome));
    v.body.parts.push_back(box(ru0, ru0 + 0.07, -hw + 0.08, hw - 0.08, top - 0.07, top, Material::Chrome));
  } else if (extra < 0.5) {
    const int n = r.range(1, 3);
    for (int i = 0; i < n; ++i) {
      const double len = r.uniform(0.3, 0.8), wid = r.uniform(0.3, 1.2), ht = r.uniform(0.15, 0.6);
      const double u0 = r.uniform(b0 + 0.1, std::max(b0 + 0.11, b1 - len - 0.1));
      const double v0 = r.uniform(-hw + wall + 0.02, std::max(-hw + wall + 0.03, hw - wall - wid - 0.02));
      v.body.parts.push_back(box(u0, u0 + len, v0, v0 + wid, floor, floor + ht, Material::Cargo, 0.02));
    }
  }
  if (wide && extra >= 0.25 && wide->chance(0.15)) {  // ladder rack over the bed and the cab roof
    v.subtype += "_rack";
    const double top = std::min(g.H + wide->u(0.05, 0.15), class_spec(v.cls).height[1] - 0.01);
    const double ua = std::max(b0 - 0.9, g.hood_len + g.ws_len + 0.1);
    for (double u : {b0 + 0.05, b1 - 0.1}) {  // uprights and cross bars
      v.body.parts.push_back(box(u, u + 0.05, -hw + 0.03, -hw + 0.08, bed_top, top, Material::Metal));
      v.body.parts.push_back(box(u, u + 0.05, hw - 0.08, hw - 0.03, bed_top, top, Material::Metal));
      v.body.parts.push_back(box(u, u + 0.05, -hw + 0.03, hw - 0.03, top - 0.05, top, Material::Metal));
    }
    v.body.parts.push_back(box(ua, b1 - 0.05, -hw + 0.03, -hw + 0.08, top - 0.05, top, Material::Metal));
    v.body.parts.push_back(box(ua, b1 - 0.05, hw - 0.08, hw - 0.03, top - 0.05, top, Material::Metal));
  }
  add_mirrors(v.body, g.hood_len + 0.08, hw, g.belt_h, r.uniform(0.17, 0.23), 0.16, Material::Trim);
  add_cabin(v.body, r, g.hood_len - 0.1, g.hood_len + g.ws_len + 0.55,
            v.kind == Subtype::DoubleCabPickup ? cab_end - 0.15 : -1.0, hw - 0.06, g.cl + 0.12, g.belt_h, g.H, 2);
  v.body.parts.push_back(cylinder_u(g.fo + 0.4, b1 - 0.2, -0.3, g.cl + 0.05, 0.035, 0.035, Material::Metal));
  return v;
}

Vehicle make_van(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Van);
  CarGeom g;
  const double t = r.uniform();
  const bool passenger = r.chance(0.6);
  int size = 0;
  if (t < 0.3) {
    set_subtype(&v, Subtype::SmallVan);  // Chevrolet N300, Renault Kangoo, Peugeot Partner, Fiat Doblo
    g.L = tn(r, 4.25, 0.2, 3.90, 4.70);
    g.W = tn(r, 1.75, 0.06, 1.60, 1.86);
    g.H = tn(r, 1.83, 0.04, 1.75, 1.95);
    g.wb = clampd(0.63 * g.L + r.normal(0, 0.05), 2.50, 2.85);
    g.R = r.uniform(0.28, 0.32);
    g.hood_len = r.uniform(0.55, 1.1);
  } else if (t < 0.7) {
    set_subtype(&v, Subtype::MediumVan);  // Toyota HiAce, Hyundai H-1/Starex, Mercedes Vito
    size = 1;
    g.L = tn(r, 5.05, 0.2, 4.70, 5.45);
    g.W = tn(r, 1.88, 0.05, 1.70, 1.96);
    g.H = tn(r, 2.0, 0.1, 1.88, 2.30);
    g.wb = clampd(0.6 * g.L + r.normal(0, 0.08), 2.90, 3.30);
    g.R = r.uniform(0.31, 0.34);
    g.hood_len = r.uniform(0.35, 0.9);
  } else {
    set_subtype(&v, Subtype::LargeVan);  // Mercedes Sprinter, Fiat Ducato, Ford Transit, Renault Master
    size = 2;
    g.L = tn(r, 6.0, 0.45, 5.40, 7.00);
    g.W = tn(r, 2.02, 0.03, 1.95, 2.10);
    g.H = r.chance(0.4) ? r.uniform(2.55, 2.80) : r.uniform(2.25, 2.55);
    g.wb = clampd(0.6 * g.L + r.normal(0, 0.1), 3.35, 4.35);
    g.R = r.uniform(0.33, 0.36);
    g.hood_len = r.uniform(0.65, 0.95);
  }
  // Wide variety: cab-over microvans (Suzuki Carry/Every, DFSK K07, Changan Star; makers' data)
  // and the large vans' high / low roofs named apart.
  static const SubtypeRow kMicro = {Subtype::Microvan,
                                    1.0,
                                    {4.02, 0.08, 3.92, 4.20},
                                    {1.63, 0.02, 1.60, 1.68},
                                    {1.88, 0.03, 1.80, 1.95},
                                    0.625,
                                    0.03,
                                    2.50,
                                    2.62,
                                    0.26,
                                    0.29};
  const bool micro = wide && wide->chance(0.18);
  if (micro) {
    set_subtype(&v, kMicro.kind);
    apply_row(kMicro, &g, wide->rng);
    g.hood_len = wide->u(0.15, 0.35);
  } else if (wide && size == 2) {
    v.subtype += g.H >= 2.55 ? "_highroof" : "_lowroof";
  }
  v.subtype += passenger ? "_passenger" : "_cargo";
  g.cl = r.uniform(0.15, 0.20);
  g.fo = clampd(r.uniform(0.15, 0.19) * g.L, 0.65, 1.0);
  if (g.fo + g.wb > g.L - 0.6) g.fo = std::max(0.6, g.L - 0.6 - g.wb);
  g.tw = r.uniform(0.19, 0.23);
  g.nose_h = r.uniform(0.48, 0.62);
  g.hood_front_h = r.uniform(0.82, 1.02);
  g.cowl_h = g.hood_front_h + r.uniform(0.12, 0.24);
  g.ws_len = r.uniform(0.45, 0.92);
  if (g.cowl_h > g.H - 0.55) g.cowl_h = g.H - 0.55;
  g.crown = r.uniform(0.01, 0.04);
  g.rear = Rear::Box;
  g.tail_h = r.uniform(0.55, 0.7);
  g.roof_end = g.L - 0.05;
  g.rear_face_glass = passenger || r.chance(0.4);
  g.belt_h = std::min(g.cowl_h + r.uniform(-0.02, 0.06), g.H - 0.5);
  g.belt_rise = r.uniform(0.0, 0.04);
  g.tumble = r.uniform(0.06, 0.16);
  g.bevel_top = r.uniform(0.05, 0.1);
  g.round_f = r.uniform(0.3, 0.5);
  g.round_r = r.uniform(0.08, 0.15);
  g.taper_f = r.uniform(0.75, 0.88);
  g.taper_r = r.uniform(0.92, 0.98);
  g.windows = passenger ? r.range(2, 4) : 1;
  g.cargo_panels = !passenger;
  g.unpainted_bumpers = r.chance(0.6);
  if (wide) vary_car(&g, *wide);
  broaden_car(static_cast<int>(VehicleClass::Van), &g, wide);
  build_car(v.body, g, r);
  add_mirrors(v.body, g.hood_len + 0.05, 0.5 * g.W, g.belt_h, r.uniform(0.18, 0.26), 0.2, Material::Trim);
  add_cabin(v.body, r, g.hood_len - 0.15, g.hood_len + g.ws_len + 0.35, passenger ? g.hood_len + g.ws_len + 1.3 : -1.0,
            0.5 * g.W - 0.07, g.cl + 0.15, g.belt_h, g.H, passenger ? 2 : 1);
  if (!passenger) {
    // Bulkhead behind the seats and some cargo seen through the front windows.
    v.body.parts.push_back(interior_box(g.hood_len + g.ws_len + 0.55, g.hood_len + g.ws_len + 0.6, -0.5 * g.W + 0.1,
                                        0.5 * g.W - 0.1, g.cl + 0.2, g.H - 0.1, Material::Metal));
  }
  add_underbody(v.body, g, r);
  if (r.chance(0.12)) {  // roof rack / ladder
    const double u0 = g.hood_len + g.ws_len + 0.2, u1 = g.L - 0.2;
    v.body.parts.push_back(box(u0, u1, -0.5 * g.W + 0.15, 0.5 * g.W - 0.15, g.H + 0.02,
                               g.H + std::min(0.08, 2.84 - g.H), Material::Metal));
  } else if (wide) {
    add_roof_equipment(v.body, *wide, g.hood_len + g.ws_len + 0.2, g.L - 0.2, 0.5 * g.W, g.H,
                       class_spec(v.cls).height[1] - 0.01, true);
  }
  (void)size;
  return v;
}

}  // namespace avc::sim::parts
