// Cars: hatchbacks, sedans, SUVs, jeeps (docs/simulator.md, "Vehicle dimensions" and "Shape variety").
#include "vehicle_parts.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace avc::sim::parts {

// ---------------------------------------------------------------------------------------------
// Classes.

Vehicle make_hatchback(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Hatchback);
  CarGeom g;
  // name, t_max, length, width, height (mean, sd, lo, hi), wheelbase (fraction of L, sd, lo, hi), wheel radius.
  static const SubtypeRow kRows[] = {// Spark, Picanto, Sandero, Polo class (A/B segment)
                                     {Subtype::CityHatchback,
                                      0.45,
                                      {3.85, 0.18, 3.45, 4.15},
                                      {1.67, 0.04, 1.58, 1.77},
                                      {1.50, 0.04, 1.42, 1.62},
                                      0.60,
                                      0.04,
                                      2.30,
                                      2.62,
                                      0.27,
                                      0.31},
                                     // Golf, Mazda3, i30, Focus class (C segment)
                                     {Subtype::CompactHatchback,
                                      0.75,
                                      {4.30, 0.12, 4.05, 4.58},
                                      {1.78, 0.03, 1.72, 1.85},
                                      {1.46, 0.03, 1.40, 1.54},
                                      0.615,
                                      0.03,
                                      2.55,
                                      2.75,
                                      0.30,
                                      0.33},
                                     // Octavia Combi, Passat Variant, Logan MCV class
                                     {Subtype::StationWagon,
                                      1.0,
                                      {4.62, 0.15, 4.25, 4.95},
                                      {1.78, 0.04, 1.70, 1.86},
                                      {1.49, 0.04, 1.42, 1.60},
                                      0.585,
                                      0.04,
                                      2.55,
                                      2.88,
                                      0.30,
                                      0.33}};
  draw_subtype(kRows, 3, &v, &g, r);
  // Wide variety: hot hatches (Golf GTI, i30 N, Civic Type R, Fiesta ST; manufacturers' data).
  static const SubtypeRow kHot = {Subtype::HotHatchback,
                                  1.0,
                                  {4.28, 0.12, 4.05, 4.55},
                                  {1.80, 0.02, 1.76, 1.85},
                                  {1.44, 0.02, 1.40, 1.49},
                                  0.615,
                                  0.03,
                                  2.55,
                                  2.75,
                                  0.32,
                                  0.35};
  const bool hot = wide && wide->chance(0.22);
  if (hot) {
    set_subtype(&v, kHot.kind);
    apply_row(kHot, &g, wide->rng);
  }
  g.cl = r.uniform(0.125, 0.185);
  if (hot) g.cl = wide->u(0.12, 0.14);
  g.fo = clampd(r.uniform(0.19, 0.22) * g.L, 0.70, 0.98);
  if (g.fo + g.wb > g.L - 0.45) g.fo = g.L - 0.45 - g.wb;
  g.tw = r.uniform(0.17, 0.22);
  g.nose_h = r.uniform(0.45, 0.56);
  g.hood_front_h = r.uniform(0.64, 0.76);
  g.cowl_h = g.hood_front_h + r.uniform(0.18, 0.28);
  g.hood_len = r.uniform(0.75, 1.05);
  g.ws_len = r.uniform(0.72, 1.0);
  g.crown = r.uniform(0.015, 0.045);
  g.belt_h = std::min(g.cowl_h + r.uniform(-0.02, 0.04), g.H - 0.42);
  g.belt_rise = r.uniform(0.02, 0.09);
  g.tumble = r.uniform(0.28, 0.45);
  g.bevel_top = r.uniform(0.035, 0.07);
  g.round_f = r.uniform(0.35, 0.6);
  g.round_r = r.uniform(0.25, 0.45);
  g.taper_f = r.uniform(0.68, 0.82);
  g.taper_r = r.uniform(0.78, 0.9);
  g.tail_h = r.uniform(0.55, 0.72);
  g.rear = Rear::Hatch;
  g.unpainted_bumpers = r.chance(0.2);
  if (v.kind == Subtype::StationWagon) {
    g.rear_glass_run = r.uniform(0.10, 0.24);
    g.deck_h = r.uniform(0.95, 1.06);
    g.windows = 3;
  } else {
    g.rear_glass_run = r.uniform(0.22, 0.48);
    g.deck_h = r.uniform(0.93, 1.05);
    g.windows = r.chance(0.8) ? 2 : 1;  // 5-door / 3-door
  }
  if (wide) {
    if (v.kind != Subtype::StationWagon) v.subtype += g.windows == 1 ? "_3door" : "_5door";
  }
  g.roof_end = g.L - 0.03 - g.rear_glass_run - r.uniform(0.02, 0.08);
  if (g.roof_end - (g.hood_len + g.ws_len) < 0.9) {
    const double excess = 0.9 - (g.roof_end - (g.hood_len + g.ws_len));
    g.hood_len -= 0.5 * excess;
    g.ws_len -= 0.5 * excess;
  }
  if (wide) vary_car(&g, *wide);
  broaden_car(static_cast<int>(VehicleClass::Hatchback), &g, wide);
  build_car(v.body, g, r);
  {
    const double reach = r.uniform(0.15, 0.21);
    const Material mm = r.chance(0.6) ? Material::Paint : Material::Trim;
    add_mirrors(v.body, g.hood_len + 0.1 * g.ws_len, 0.5 * g.W, g.belt_h, reach, 0.13, mm);
  }
  add_cabin(v.body, r, g.hood_len - 0.1, g.hood_len + g.ws_len + 0.35 * (g.roof_end - g.hood_len - g.ws_len) + 0.2,
            g.roof_end - 0.15, 0.5 * g.W - 0.05, g.cl + 0.05, g.belt_h, g.H, 2);
  add_underbody(v.body, g, r);
  if (hot)  // roof spoiler over the tailgate
    v.body.parts.push_back(box(g.roof_end - 0.25, g.roof_end + 0.02, -0.5 * g.W + 0.15, 0.5 * g.W - 0.15, g.H - 0.04,
                               g.H + 0.01, Material::Trim));
  if (wide)
    add_roof_equipment(v.body, *wide, g.hood_len + g.ws_len + 0.1, g.roof_end - 0.1, 0.5 * g.W, g.H,
                       class_spec(v.cls).height[1] - 0.01, false);
  if (v.kind == Subtype::StationWagon && r.chance(0.5)) {
    v.body.parts.push_back(box(g.hood_len + g.ws_len + 0.1, g.roof_end - 0.1, -0.5 * g.W + 0.15, -0.5 * g.W + 0.19,
                               g.H - 0.01, g.H + 0.04, Material::Trim));
    v.body.parts.push_back(box(g.hood_len + g.ws_len + 0.1, g.roof_end - 0.1, 0.5 * g.W - 0.19, 0.5 * g.W - 0.15,
                               g.H - 0.01, g.H + 0.04, Material::Trim));
  }
  return v;
}

Vehicle make_sedan(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Sedan);
  CarGeom g;
  // As kRows of make_hatchback; the wheel radius is drawn below for every sedan.
  static const SubtypeRow kRows[] = {// Logan, Aveo, Sail, Versa class
                                     {Subtype::CompactSedan,
                                      0.5,
                                      {4.36, 0.12, 4.10, 4.62},
                                      {1.71, 0.04, 1.64, 1.79},
                                      {1.50, 0.03, 1.44, 1.57},
                                      0.585,
                                      0.03,
                                      2.45,
                                      2.68,
                                      0,
                                      0},
                                     // Corolla, Mazda3 sedan, Civic, Cerato class
                                     {Subtype::MidsizeSedan,
                                      0.85,
                                      {4.62, 0.10, 4.45, 4.82},
                                      {1.78, 0.03, 1.72, 1.84},
                                      {1.45, 0.03, 1.39, 1.51},
                                      0.58,
                                      0.03,
                                      2.60,
                                      2.78,
                                      0,
                                      0},
                                     // Camry, Mazda6, Accord, E-class class
                                     {Subtype::FullsizeSedan,
                                      1.0,
                                      {4.88, 0.10, 4.70, 5.10},
                                      {1.84, 0.03, 1.78, 1.91},
                                      {1.46, 0.03, 1.40, 1.52},
                                      0.58,
                                      0.03,
                                      2.75,
                                      2.97,
                                      0,
                                      0}};
  draw_subtype(kRows, 3, &v, &g, r);
  // Wide variety: fastback / liftback saloons (Arteon, A5 Sportback, Stinger, Superb).
  static const SubtypeRow kFastback = {Subtype::FastbackSedan,
                                       1.0,
                                       {4.82, 0.1, 4.60, 5.05},
                                       {1.85, 0.02, 1.80, 1.90},
                                       {1.43, 0.02, 1.39, 1.48},
                                       0.59,
                                       0.03,
                                       2.75,
                                       2.95,
                                       0,
                                       0};
  const bool fastback = wide && wide->chance(0.2);
  if (fastback) {
    set_subtype(&v, kFastback.kind);
    apply_row(kFastback, &g, wide->rng);
  }
  g.cl = r.uniform(0.125, 0.175);
  g.fo = clampd(r.uniform(0.19, 0.215) * g.L, 0.80, 1.05);
  if (g.fo + g.wb > g.L - 0.75) g.fo = g.L - 0.75 - g.wb;
  g.R = r.uniform(0.29, 0.33);
  if (fastback) g.R = wide->u(0.32, 0.35);
  g.tw = r.uniform(0.18, 0.23);
  g.nose_h = r.uniform(0.45, 0.55);
  g.hood_front_h = r.uniform(0.64, 0.76);
  g.cowl_h = g.hood_front_h + r.uniform(0.20, 0.28);
  g.hood_len = r.uniform(1.0, 1.35);
  g.ws_len = r.uniform(0.72, 0.98);
  const double rem = g.L - g.hood_len - g.ws_len;
  const double roof = rem * r.uniform(0.40, 0.50);
  g.rear_glass_run = rem * r.uniform(0.24, 0.33);
  g.roof_end = g.hood_len + g.ws_len + roof;
  if (fastback) {  // the roof ends earlier and the rear glass runs down to a short deck
    const double d = roof * wide->u(0.25, 0.4);
    g.roof_end -= d;
    g.rear_glass_run += d;
  }
  if (g.L - (g.roof_end + g.rear_glass_run) < 0.35) g.rear_glass_run = g.L - g.roof_end - 0.35;
  g.deck_h = r.uniform(0.98, 1.10);
  g.tail_h = r.uniform(0.56, 0.70);
  g.crown = r.uniform(0.015, 0.04);
  g.belt_h = std::min(g.cowl_h + r.uniform(-0.03, 0.03), g.H - 0.44);
  g.belt_rise = r.uniform(0.03, 0.09);
  g.tumble = r.uniform(0.32, 0.48);
  g.bevel_top = r.uniform(0.035, 0.065);
  g.round_f = r.uniform(0.38, 0.6);
  g.round_r = r.uniform(0.3, 0.5);
  g.taper_f = r.uniform(0.68, 0.8);
  g.taper_r = r.uniform(0.78, 0.9);
  g.rear = Rear::Notch;
  g.windows = 2;
  g.unpainted_bumpers = r.chance(0.12);
  if (wide) vary_car(&g, *wide);
  build_car(v.body, g, r);
  {
    const double reach = r.uniform(0.15, 0.21);
    const Material mm = r.chance(0.7) ? Material::Paint : Material::Trim;
    add_mirrors(v.body, g.hood_len + 0.1 * g.ws_len, 0.5 * g.W, g.belt_h, reach, 0.13, mm);
  }
  add_cabin(v.body, r, g.hood_len - 0.1, g.hood_len + g.ws_len + 0.4 * roof + 0.15, g.roof_end - 0.1, 0.5 * g.W - 0.05,
            g.cl + 0.05, g.belt_h, g.H, 2);
  add_underbody(v.body, g, r);
  if (wide)
    add_roof_equipment(v.body, *wide, g.hood_len + g.ws_len + 0.1, g.roof_end - 0.1, 0.5 * g.W, g.H,
                       class_spec(v.cls).height[1] - 0.01, false);
  return v;
}

Vehicle make_suv(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Suv);
  CarGeom g;
  const double t = r.uniform();
  double rails = r.chance(0.6) ? r.uniform(0.03, 0.06) : 0.0;
  if (t < 0.6) {
    set_subtype(&v, Subtype::CompactCrossover);  // Duster, Tucson, CX-5, RAV4, Sportage class
    g.L = tn(r, 4.42, 0.15, 4.10, 4.72);
    g.W = tn(r, 1.83, 0.04, 1.76, 1.90);
    g.H = tn(r, 1.66, 0.04, 1.56, 1.78) - rails;
    g.wb = clampd(0.6 * g.L + r.normal(0, 0.03), 2.55, 2.75);
    g.cl = r.uniform(0.165, 0.22);
    g.R = r.uniform(0.32, 0.36);
  } else if (t < 0.9) {
    set_subtype(&v, Subtype::MidsizeSuv);  // Fortuner, Prado, Santa Fe, Explorer class
    g.L = tn(r, 4.80, 0.10, 4.60, 5.00);
    g.W = tn(r, 1.88, 0.04, 1.82, 1.96);
    g.H = tn(r, 1.80, 0.05, 1.70, 1.92) - rails;
    g.wb = clampd(0.58 * g.L + r.normal(0, 0.03), 2.70, 2.88);
    g.cl = r.uniform(0.18, 0.235);
    g.R = r.uniform(0.35, 0.39);
  } else {
    set_subtype(&v, Subtype::LargeSuv);  // Tahoe, Land Cruiser 200, Expedition class
    g.L = tn(r, 5.10, 0.08, 4.95, 5.25);
    g.W = tn(r, 2.0, 0.03, 1.95, 2.06);
    g.H = tn(r, 1.90, 0.03, 1.84, 1.97) - rails;
    g.wb = clampd(0.57 * g.L + r.normal(0, 0.03), 2.85, 3.06);
    g.cl = r.uniform(0.19, 0.235);
    g.R = r.uniform(0.37, 0.40);
  }
  // Wide variety: coupé-roof SUVs (X4/X6, GLC Coupé, Arkana, Tucson-like fastbacks).
  static const SubtypeRow kCoupe = {Subtype::CoupeSuv,
                                    1.0,
                                    {4.70, 0.15, 4.45, 4.95},
                                    {1.90, 0.03, 1.82, 1.98},
                                    {1.63, 0.03, 1.57, 1.70},
                                    0.6,
                                    0.03,
                                    2.70,
                                    2.95,
                                    0.34,
                                    0.38};
  const bool coupe = wide && wide->chance(0.2);
  if (coupe) {
    set_subtype(&v, kCoupe.kind);
    apply_row(kCoupe, &g, wide->rng);
    rails = 0.0;
  }
  g.fo = clampd(r.uniform(0.18, 0.21) * g.L, 0.80, 1.05);
  if (g.fo + g.wb > g.L - 0.7) g.fo = g.L - 0.7 - g.wb;
  g.tw = r.uniform(0.21, 0.26);
  g.nose_h = r.uniform(0.55, 0.68);
  g.hood_front_h = r.uniform(0.84, 0.99);
  g.cowl_h = g.hood_front_h + r.uniform(0.14, 0.24);
  g.hood_len = r.uniform(1.0, 1.35);
  g.ws_len = r.uniform(0.58, 0.85);
  g.crown = r.uniform(0.015, 0.04);
  g.rear = r.chance(0.75) ? Rear::Hatch : Rear::Box;
  g.rear_glass_run = r.uniform(0.14, 0.36);
  g.deck_h = r.uniform(1.08, 1.25);
  g.tail_h = r.uniform(0.68, 0.82);
  const bool boxy = wide && !coupe && g.rear == Rear::Box;
  if (coupe) {  // long, raked rear window down to a low tail
    g.rear = Rear::Hatch;
    g.rear_glass_run = wide->u(0.55, 0.85);
    g.deck_h = wide->u(1.0, 1.12);
  } else if (boxy) {
    set_subtype(&v, Subtype::BoxySuv);  // G-class, Defender 110, Land Cruiser, Bronco 4-door
  }
  g.roof_end = g.L - 0.04 - (g.rear == Rear::Hatch ? g.rear_glass_run : 0.0) - r.uniform(0.02, 0.08);
  g.rear_face_glass = true;
  g.belt_h = std::min(g.cowl_h + r.uniform(-0.03, 0.05), g.H - 0.45);
  g.belt_rise = r.uniform(0.02, 0.1);
  g.tumble = r.uniform(0.22, 0.38);
  g.bevel_top = r.uniform(0.03, 0.07);
  g.round_f = r.uniform(0.35, 0.55);
  g.round_r = r.uniform(0.25, 0.4);
  g.taper_f = r.uniform(0.72, 0.85);
  g.taper_r = r.uniform(0.82, 0.92);
  g.windows = 3;
  g.unpainted_bumpers = r.chance(0.5);
  g.arch_gap = r.uniform(0.04, 0.07);
  if (wide) vary_car(&g, *wide);
  if (boxy) {  // upright glass, flat roof, square corners
    g.tumble = wide->u(0.06, 0.18);
    g.crown = wide->u(0.0, 0.015);
    g.taper_f = wide->u(0.85, 0.95);
    g.ws_len *= 0.75;
  }
  broaden_car(static_cast<int>(VehicleClass::Suv), &g, wide);
  std::size_t si = build_car(v.body, g, r);
  (void)si;
  {
    const double reach = r.uniform(0.17, 0.23);
    const Material mm = r.chance(0.5) ? Material::Paint : Material::Trim;
    add_mirrors(v.body, g.hood_len + 0.1 * g.ws_len, 0.5 * g.W, g.belt_h, reach, 0.15, mm);
  }
  add_cabin(v.body, r, g.hood_len - 0.1, g.hood_len + g.ws_len + 0.55, g.roof_end - 0.55, 0.5 * g.W - 0.06, g.cl + 0.1,
            g.belt_h, g.H, 2);
  add_underbody(v.body, g, r);
  if (rails > 0.0) {
    const double u0 = g.hood_len + g.ws_len + 0.12, u1 = g.roof_end - 0.08;
    v.body.parts.push_back(box(u0, u1, -0.5 * g.W + 0.14, -0.5 * g.W + 0.18, g.H - 0.01, g.H + rails, Material::Trim));
    v.body.parts.push_back(box(u0, u1, 0.5 * g.W - 0.18, 0.5 * g.W - 0.14, g.H - 0.01, g.H + rails, Material::Trim));
  }
  if (wide && rails == 0.0)
    add_roof_equipment(v.body, *wide, g.hood_len + g.ws_len + 0.1, g.roof_end - 0.1, 0.5 * g.W, g.H,
                       class_spec(v.cls).height[1] - 0.01, false);
  if (r.chance(0.12)) {  // spare wheel on the tailgate (older SUVs)
    const double Rs = g.R * 0.95;
    v.body.parts.push_back(
        cylinder_u(g.L, g.L + 0.22, r.uniform(-0.2, 0.2), g.tail_h + Rs + 0.05, Rs, Rs, Material::Tyre));
  }
  return v;
}

Vehicle make_jeep(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Jeep);
  CarGeom g;
  const double t = r.uniform();
  bool soft = false;
  double spare_p = 0.8;
  if (t < 0.2) {
    set_subtype(&v, Subtype::ClassicJeep);  // Willys CJ-3B/CJ-5, Toyota FJ40 (Colombian "campero")
    g.L = tn(r, 3.30, 0.08, 3.05, 3.50);
    g.W = tn(r, 1.62, 0.04, 1.55, 1.72);
    g.H = tn(r, 1.86, 0.05, 1.72, 1.98);
    g.wb = r.uniform(2.03, 2.30);
    g.cl = r.uniform(0.20, 0.27);
    g.R = r.uniform(0.34, 0.38);
    soft = r.chance(0.6);
    spare_p = 0.9;
  } else if (t < 0.55) {
    set_subtype(&v, Subtype::CompactJeep);  // Suzuki Jimny/Samurai, Vitara 3-door, Lada Niva
    g.L = tn(r, 3.50, 0.12, 3.25, 3.80);
    g.W = tn(r, 1.65, 0.03, 1.58, 1.73);
    g.H = tn(r, 1.72, 0.04, 1.65, 1.83);
    g.wb = r.uniform(2.20, 2.40);
    g.cl = r.uniform(0.20, 0.25);
    g.R = r.uniform(0.33, 0.36);
    soft = r.chance(0.1);
    spare_p = 0.85;
  } else {
    set_subtype(&v, Subtype::OffroadJeep);  // Wrangler, Land Cruiser 70, Defender, Patrol, Montero 3-door
    g.L = tn(r, 4.30, 0.25, 3.85, 4.70);
    g.W = tn(r, 1.86, 0.05, 1.76, 1.96);
    g.H = tn(r, 1.88, 0.05, 1.78, 1.98);
    g.wb = clampd(0.58 * g.L + r.normal(0, 0.08), 2.30, 2.95);
    g.cl = r.uniform(0.21, 0.28);
    g.R = r.uniform(0.36, 0.41);
    soft = r.chance(0.15);
    spare_p = 0.75;
  }
  const bool spare = r.chance(spare_p);
  const double spare_depth = spare ? r.uniform(0.22, 0.30) : 0.0;
  const bool bullbar = r.chance(0.25);
  g.u_start = bullbar ? r.uniform(0.05, 0.09) : 0.0;
  const double L_body = g.L;  // body length; the spare wheel adds to the overall length
  g.fo = clampd(r.uniform(0.15, 0.2) * g.L, 0.55, 0.85) + g.u_start;
  if (g.fo + g.wb > L_body - 0.35) g.wb = L_body - 0.35 - g.fo;
  const double flare = r.chance(0.7) ? r.uniform(0.035, 0.07) : 0.0;
  const double W_shell = g.W - 2.0 * flare;
  CarGeom gs = g;
  gs.W = W_shell;
  gs.tw = r.uniform(0.22, 0.29);
  gs.wheel_inset = -flare + 0.02;  // tyres flush with the flares
  gs.nose_h = r.uniform(0.55, 0.72);
  gs.hood_front_h = r.uniform(0.96, 1.14);
  gs.cowl_h = gs.hood_front_h + r.uniform(0.01, 0.06);
  gs.hood_len = (t < 0.2 ? r.uniform(0.85, 1.1) : r.uniform(0.95, 1.45)) + g.u_start;
  gs.hood_len -= g.u_start;
  gs.ws_len = r.uniform(0.08, 0.32);
  gs.crown = r.uniform(0.0, 0.02);
  gs.rear = Rear::Box;
  gs.tail_h = r.uniform(0.58, 0.76);
  gs.roof_end = L_body - 0.04;
  gs.rear_face_glass = true;
  gs.belt_h = std::min(gs.cowl_h + r.uniform(0.0, 0.08), gs.H - 0.42);
  gs.belt_rise = r.uniform(0.0, 0.04);
  gs.tumble = r.uniform(0.02, 0.12);
  gs.bevel_top = soft ? r.uniform(0.06, 0.1) : r.uniform(0.015, 0.05);
  gs.bevel_bottom = r.uniform(0.02, 0.05);
  gs.round_f = r.uniform(0.1, 0.25);
  gs.round_r = r.uniform(0.08, 0.2);
  gs.taper_f = r.uniform(0.88, 0.97);
  gs.taper_r = r.uniform(0.9, 0.98);
  gs.windows = (t < 0.55) ? 2 : r.range(2, 3);
  gs.unpainted_bumpers = r.chance(0.6);
  gs.roof_material = soft ? Material::Cloth : Material::Paint;
  gs.arch_gap = r.uniform(0.05, 0.09);
  gs.L = L_body;
  if (wide) {
    if (soft) v.subtype += "_softtop";
    gs.hood_len *= wide->u(0.9, 1.1);
    gs.R *= wide->u(0.95, 1.06);
    gs.arch_gap = wide->u(0.04, 0.12);
    gs.belt_h = std::min(gs.belt_h + wide->u(-0.05, 0.05), gs.H - 0.38);
    gs.crown = wide->u(0.0, 0.03);
    gs.tumble = wide->u(0.0, 0.15);
  }
  build_car(v.body, gs, r);
  const double hws = 0.5 * W_shell;
  if (flare > 0.0) {
    for (double ua : v.body.axle_u) {
      const double top = 2.0 * gs.R + gs.arch_gap;
      v.body.parts.push_back(
          box(ua - gs.R - 0.14, ua + gs.R + 0.14, -hws - flare, -hws + 0.02, top - 0.05, top + 0.04, Material::Trim));
      v.body.parts.push_back(
          box(ua - gs.R - 0.14, ua + gs.R + 0.14, hws - 0.02, hws + flare, top - 0.05, top + 0.04, Material::Trim));
    }
  }
  if (bullbar) {
    const Material m = r.chance(0.5) ? Material::Chrome : Material::Trim;
    v.body.parts.push_back(box(0.0, g.u_start + 0.01, -0.55 * hws, 0.55 * hws, gs.nose_h - 0.2,
                               gs.hood_front_h - r.uniform(0.02, 0.15), m));
  }
  if (spare) {
    const double Rs = gs.R * r.uniform(0.93, 1.0);
    const double cw = clampd(gs.tail_h + r.uniform(0.1, 0.35), Rs + 0.3, gs.H - Rs - 0.08);
    v.body.parts.push_back(cylinder_u(L_body, L_body + spare_depth, r.uniform(-0.25, 0.1), cw, Rs, Rs, Material::Tyre));
    v.body.parts.push_back(
        cylinder_u(L_body, L_body + spare_depth - 0.03, 0.0, cw, 0.55 * Rs, 0.55 * Rs, Material::Rim));
  }
  if (r.chance(0.3)) {  // side steps
    v.body.parts.push_back(box(gs.fo + gs.R + 0.05, gs.fo + gs.wb - gs.R - 0.05, -hws + 0.02, -hws + 0.16, gs.cl + 0.02,
                               gs.cl + 0.07, Material::Trim));
    v.body.parts.push_back(box(gs.fo + gs.R + 0.05, gs.fo + gs.wb - gs.R - 0.05, hws - 0.16, hws - 0.02, gs.cl + 0.02,
                               gs.cl + 0.07, Material::Trim));
  }
  if (!soft && r.chance(0.2)) {  // roof rack
    const double u0 = gs.hood_len + gs.ws_len + 0.15, u1 = L_body - 0.15;
    v.body.parts.push_back(box(u0, u1, -hws + 0.1, -hws + 0.14, gs.H - 0.01, gs.H + 0.06, Material::Metal));
    v.body.parts.push_back(box(u0, u1, hws - 0.14, hws - 0.1, gs.H - 0.01, gs.H + 0.06, Material::Metal));
    v.body.parts.push_back(box(0.5 * (u0 + u1) - 0.03, 0.5 * (u0 + u1) + 0.03, -hws + 0.1, hws - 0.1, gs.H + 0.03,
                               gs.H + 0.06, Material::Metal));
  }
  add_mirrors(v.body, gs.hood_len + 0.02, hws, gs.belt_h, r.uniform(0.12, 0.2), 0.14, Material::Trim);
  add_cabin(v.body, r, gs.hood_len - 0.15, gs.hood_len + 0.75, L_body - 0.6, hws - 0.06, gs.cl + 0.12, gs.belt_h, gs.H,
            L_body > 3.6 ? 2 : 1);
  add_underbody(v.body, gs, r);
  g.L = L_body + spare_depth;
  return v;
}

}  // namespace avc::sim::parts
