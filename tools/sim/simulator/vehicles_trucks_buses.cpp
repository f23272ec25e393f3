// Trucks and buses (docs/simulator.md, "Vehicle dimensions" and "Shape variety").
#include "vehicle_parts.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace avc::sim::parts {

// Truck and bus helpers ------------------------------------------------------------------------

// A cab-over or conventional truck cab as a shell from u = 0 to cab_len.
namespace {

Part truck_cab(double cab_len, double W, double H, double bottom, double fo, double R, bool conventional,
               double hood_len, Rng& r) {
  Part p;
  p.kind = PartKind::Shell;
  p.u0 = 0.0;
  p.u1 = cab_len;
  ShellShape& s = p.shell;
  const double bumper_top = r.uniform(0.65, 0.85);
  if (conventional) {
    const double hood_h = r.uniform(1.35, 1.65);
    s.top.add(0.0, bumper_top - 0.1);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.04, bumper_top + 0.25);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.12, hood_h - 0.1);
    s.top_material.push_back(Material::Paint);
    s.top.add(hood_len, hood_h);
    s.top_material.push_back(Material::Glass);
    s.top.add(hood_len + r.uniform(0.25, 0.45), H - 0.04);
    s.top_material.push_back(Material::Paint);
    s.top.add(cab_len - 0.05, H);
    s.top_material.push_back(Material::Paint);
    s.top.add(cab_len, H - 0.2);
    s.belt.add(0.0, hood_h - 0.2);
    s.belt.add(hood_len, hood_h);
    s.belt.add(cab_len, hood_h + 0.05);
  } else {
    const double belt = r.uniform(1.25, 1.55);
    const double ws_top = H - r.uniform(0.15, 0.3);
    const double rake = r.uniform(0.05, 0.25);
    s.top.add(0.0, bumper_top - 0.1);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.04, belt - 0.05);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.06 + 0.2 * rake, belt + 0.05);
    s.top_material.push_back(Material::Glass);
    s.top.add(0.08 + rake, ws_top);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.25 + rake, H);
    s.top_material.push_back(Material::Paint);
    s.top.add(cab_len - 0.05, H);
    s.top_material.push_back(Material::Paint);
    s.top.add(cab_len, H - 0.15);
    s.belt.add(0.0, belt);
    s.belt.add(cab_len, belt + 0.02);
  }
  monotone(&s.top);
  s.bottom.add(0.0, bumper_top - 0.35);
  s.bottom.add(0.1, bottom);
  s.bottom.add(cab_len, bottom);
  const double hw = 0.5 * W;
  const double round_f = r.uniform(0.08, 0.2);
  const double taper_f = r.uniform(0.85, 0.95);
  s.half_width = plan(cab_len, hw, round_f, 0.05, taper_f, 0.97);
  s.tumble = r.uniform(0.02, 0.08);
  s.bevel_top = r.uniform(0.04, 0.12);
  s.bevel_bottom = 0.03;
  s.rocker_inset = 0.02;
  s.shoulder_drop = 0.05;
  s.window_frame = 0.04;
  const double door0 = conventional ? hood_len + 0.15 : r.uniform(0.3, 0.5);
  s.side_windows.push_back({door0, cab_len - r.uniform(0.15, 0.35)});
  s.bumper_front_u = 0.12;
  s.bumper_top_w = bumper_top;
  s.bumper_material = r.chance(0.6) ? Material::Trim : Material::Paint;
  s.lamp_depth_u = 0.06;
  s.lamp_w0 = bumper_top - 0.2;
  s.lamp_w1 = bumper_top;
  s.arches.push_back(Arch{fo, R, R + 0.06, 0.0});
  (void)fo;
  return p;
}

enum class TruckBody { Box, Flatbed, Tanker, Dump, Curtain, Tipper };

/// Where a truck's body goes: from body0 to L, half-width hw, floor at floor_h, on rails whose
/// top is rail_top, behind a cab cab_len long and cab_h high.
struct TruckFrame {
  double body0, L, hw, floor_h, rail_top, cab_h, cab_len;
};

/// The body of one kind on the frame; names the subtype; *Hb is the body height (a flatbed's
/// load sets it).
void add_truck_body(TruckBody body, const TruckFrame& f, Rng& r, Wide* wide, Vehicle& v, double* Hb_io) {
  Body& b = v.body;
  const double body0 = f.body0, L = f.L, hw = f.hw, floor_h = f.floor_h, rail_top = f.rail_top, cab_h = f.cab_h,
               cab_len = f.cab_len;
  double& Hb = *Hb_io;
  switch (body) {
    case TruckBody::Box: {
      set_subtype(&v, Subtype::BoxTruck);
      Part bx = box(body0, L, -hw, hw, floor_h, Hb, Material::Metal, r.uniform(0.01, 0.04));
      b.parts.push_back(bx);
      b.parts.push_back(box(body0, L - 0.05, -hw + 0.05, hw - 0.05, rail_top - 0.02, floor_h, Material::Metal));
      b.commercial_decals = r.chance(0.6);
      if (r.chance(0.25)) {  // refrigeration unit on the front wall
        b.parts.push_back(box(body0 - 0.02, body0 + 0.01, -0.6, 0.6, Hb - 0.7, Hb - 0.1, Material::Metal));
      }
      break;
    }
    case TruckBody::Flatbed: {
      set_subtype(&v, Subtype::StakeTruck);
      const double deck = floor_h;
      b.parts.push_back(box(body0, L, -hw, hw, deck - 0.12, deck, Material::Cargo));
      const double wall_h = r.uniform(0.45, std::min(1.4, Hb - deck - 0.05));
      const int slats = r.range(2, 4);
      const double slat_h = wall_h / (2.0 * slats - 1.0);
      for (int i = 0; i < slats; ++i) {
        const double w0 = deck + 0.1 + 2.0 * i * slat_h;
        b.parts.push_back(box(body0, L, -hw, -hw + 0.05, w0, w0 + slat_h, Material::Cargo));
        b.parts.push_back(box(body0, L, hw - 0.05, hw, w0, w0 + slat_h, Material::Cargo));
      }
      b.parts.push_back(box(body0, body0 + 0.06, -hw, hw, deck, deck + wall_h + 0.1, Material::Cargo));
      b.parts.push_back(box(L - 0.06, L, -hw, hw, deck, deck + wall_h * 0.7, Material::Cargo));
      double top = std::max(deck + wall_h + 0.1, cab_h);
      if (r.chance(0.65)) {  // load
        const int n = r.range(1, 5);
        for (int i = 0; i < n; ++i) {
          const double len = r.uniform(0.4, 1.6), wid = r.uniform(0.4, 2.0 * hw - 0.2);
          const double ht = r.uniform(0.3, std::max(0.31, std::min(1.8, 3.95 - deck)));
          const double u0 = r.uniform(body0 + 0.1, std::max(body0 + 0.11, L - len - 0.1));
          const double v0 = r.uniform(-hw + 0.06, std::max(-hw + 0.07, hw - 0.06 - wid));
          b.parts.push_back(box(u0, u0 + len, v0, v0 + wid, deck, deck + ht, Material::Cargo, 0.03));
          top = std::max(top, deck + ht);
        }
      }
      Hb = std::min(top, 4.0);
      break;
    }
    case TruckBody::Tanker: {
      set_subtype(&v, Subtype::TankerTruck);
      const double rw = std::min(r.uniform(0.55, 0.9), 0.5 * (Hb - rail_top));
      b.parts.push_back(cylinder_u(body0 + 0.05, L - 0.15, 0.0, rail_top + rw, hw - 0.03, rw, Material::Metal));
      b.parts.push_back(
          box(body0 + 0.4, L - 0.5, -0.25, 0.25, rail_top + 2 * rw - 0.02, rail_top + 2 * rw + 0.06, Material::Metal));
      break;
    }
    case TruckBody::Dump: {
      set_subtype(&v, Subtype::DumpTruck);
      const double wall_h = r.uniform(0.6, 1.1);
      const double top = std::min(floor_h + wall_h, 3.9);
      b.parts.push_back(box(body0, L, -hw, hw, floor_h - 0.15, floor_h, Material::Metal));
      b.parts.push_back(box(body0, L, -hw, -hw + 0.08, floor_h, top, Material::Metal));
      b.parts.push_back(box(body0, L, hw - 0.08, hw, floor_h, top, Material::Metal));
      b.parts.push_back(box(body0, body0 + 0.1, -hw, hw, floor_h, top + 0.2, Material::Metal));
      b.parts.push_back(box(L - 0.08, L, -hw, hw, floor_h, top, Material::Metal));
      if (r.chance(0.5))
        b.parts.push_back(box(body0 + 0.1, L - 0.08, -hw + 0.08, hw - 0.08, floor_h,
                              floor_h + r.uniform(0.2, wall_h + 0.15), Material::Cargo, 0.3));
      break;
    }
    case TruckBody::Curtain: {
      set_subtype(&v, Subtype::CurtainsiderTruck);
      b.parts.push_back(box(body0, L, -hw, hw, Hb - 0.12, Hb, Material::Metal, 0.02));  // roof
      b.parts.push_back(box(body0, L, -hw + 0.01, hw - 0.01, floor_h, Hb - 0.12, Material::Cloth));
      b.parts.push_back(box(body0, body0 + 0.08, -hw, hw, floor_h, Hb, Material::Metal));
      b.parts.push_back(box(body0, L - 0.05, -hw, hw, floor_h - 0.15, floor_h, Material::Metal));
      b.commercial_decals = wide->chance(0.5);
      break;
    }
    case TruckBody::Tipper: {
      set_subtype(&v, Subtype::TipperTruck);
      const double wall_h = wide->u(0.9, 1.5);
      const double top = std::min(floor_h + wall_h, 3.9);
      b.parts.push_back(box(body0, L, -hw, hw, floor_h - 0.2, floor_h, Material::Metal));
      b.parts.push_back(box(body0, L, -hw, -hw + 0.1, floor_h, top, Material::Metal));
      b.parts.push_back(box(body0, L, hw - 0.1, hw, floor_h, top, Material::Metal));
      b.parts.push_back(box(L - 0.1, L, -hw, hw, floor_h + 0.1, top, Material::Metal));
      // Cab guard: the front wall continues forward over the cab roof.
      const double guard = std::min(top + 0.1, 3.98);
      if (guard > cab_h + 0.05)
        b.parts.push_back(box(std::max(0.3, cab_len - wide->u(0.4, 0.9)), body0 + 0.12, -hw + 0.05, hw - 0.05,
                              guard - 0.06, guard, Material::Metal));
      b.parts.push_back(box(body0, body0 + 0.12, -hw, hw, floor_h, guard, Material::Metal));
      if (wide->chance(0.6))
        b.parts.push_back(box(body0 + 0.12, L - 0.1, -hw + 0.1, hw - 0.1, floor_h, floor_h + wide->u(0.3, wall_h + 0.2),
                              Material::Cargo, 0.4));
      break;
    }
  }
}

enum class BusKind { Urban, Coach };

// Wide variety: the big buses as urban low-floor buses or intercity coaches (high floor, high
// beltline, raked windscreen); bonneted minibuses named apart. EU 97/27/EC limits.
BusKind wide_bus_kind(Wide* wide, bool mini, bool hooded, Vehicle* v, double* H, double* cl, double* R) {
  BusKind big = BusKind::Urban;
  if (!wide) return big;
  if (mini) {
    if (hooded) set_subtype(v, Subtype::MinibusBonneted);
  } else if (wide->chance(0.5)) {
    big = BusKind::Coach;
    set_subtype(v, Subtype::IntercityCoach);
    *H = tn(wide->rng, 3.48, 0.1, 3.30, 3.62);
    *cl = wide->u(0.26, 0.33);
  } else {
    set_subtype(v, Subtype::UrbanLowfloorBus);
    *H = tn(wide->rng, 3.05, 0.1, 2.90, 3.30);
    *cl = wide->u(0.19, 0.25);
  }
  *R *= wide->u(0.96, 1.04);
  return big;
}

// Roof pods (wide, urban buses), an air-conditioning unit or a luggage rack.
void add_bus_roof(Body& b, Rng& r, Wide* wide, bool mini, BusKind big, double L, double H, double hw) {
  if (wide && !mini && big == BusKind::Urban && wide->chance(0.6)) {  // CNG tanks, batteries, AC
    const double ul = wide->u(2.0, 0.6 * L);
    const double u0 = wide->u(0.1 * L, 0.35 * L);
    b.parts.push_back(box(u0, u0 + ul, -hw + 0.25, hw - 0.25, H - 0.06, H + wide->u(0.2, 0.34), Material::Paint, 0.1));
  } else if (r.chance(0.5)) {  // roof air-conditioning unit
    const double ul = r.uniform(1.5, 3.0);
    const double u0 = r.uniform(0.15 * L, 0.5 * L);
    b.parts.push_back(box(u0, u0 + ul, -0.8, 0.8, H - 0.06, H + r.uniform(0.12, 0.22), Material::Paint, 0.06));
  } else if (!mini && r.chance(0.2)) {  // luggage rack
    b.parts.push_back(box(0.3 * L, 0.8 * L, -hw + 0.2, hw - 0.2, H - 0.04, H + 0.12, Material::Metal));
  }
}

// Mirrors, and the seat rows and passengers behind the windows.
void add_bus_cabin(Body& b, Rng& r, double L, double hw, double belt) {
  {
    const double mw = r.uniform(1.7, 2.2);
    const double reach = r.uniform(0.2, 0.35);
    const double mh = r.uniform(0.3, 0.45);
    add_mirrors(b, 0.05, hw, mw, reach, mh, Material::Trim);
  }
  b.parts.push_back(interior_box(0.1, 0.8, -hw + 0.1, hw - 0.1, belt - 0.3, belt + 0.05, Material::Interior));
  for (double u = 1.6; u < L - 0.8; u += r.uniform(0.75, 0.9)) {
    b.parts.push_back(interior_box(u, u + 0.1, -hw + 0.12, -0.25, 0.9, belt + 0.4, Material::Interior));
    b.parts.push_back(interior_box(u, u + 0.1, 0.25, hw - 0.12, 0.9, belt + 0.4, Material::Interior));
    if (r.chance(0.35))
      b.parts.push_back(
          ellipsoid(u - 0.1, -hw + 0.45, belt + r.uniform(0.45, 0.6), 0.1, 0.08, 0.115, Material::Skin, true));
    if (r.chance(0.35))
      b.parts.push_back(
          ellipsoid(u - 0.1, hw - 0.45, belt + r.uniform(0.45, 0.6), 0.1, 0.08, 0.115, Material::Skin, true));
  }
  b.parts.push_back(ellipsoid(0.95, 0.5, belt + 0.45, 0.1, 0.08, 0.115, Material::Skin, true));  // driver
}

}  // namespace

Vehicle make_truck(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Truck);
  Body& b = v.body;
  const double ts = r.uniform();
  double L, W, Hb, wb, R, cab_h, cl;
  int size;
  if (ts < 0.45) {
    size = 0;  // Chevrolet NHR/NKR, Hyundai HD65, JAC, Foton light trucks
    L = tn(r, 5.9, 0.4, 4.80, 6.60);
    W = tn(r, 2.02, 0.1, 1.80, 2.25);
    Hb = tn(r, 2.75, 0.2, 2.20, 3.15);
    wb = clampd(0.55 * L + r.normal(0, 0.15), 2.50, 3.80);
    R = r.uniform(0.36, 0.40);
    cab_h = r.uniform(2.05, 2.35);
    cl = r.uniform(0.18, 0.24);
  } else if (ts < 0.8) {
    size = 1;  // Chevrolet NPR/NQR, Hino 300/500, Hyundai HD78
    L = tn(r, 7.5, 0.5, 6.50, 8.60);
    W = tn(r, 2.30, 0.1, 2.10, 2.50);
    Hb = tn(r, 3.15, 0.2, 2.70, 3.60);
    wb = clampd(0.57 * L + r.normal(0, 0.2), 3.80, 5.00);
    R = r.uniform(0.40, 0.47);
    cab_h = r.uniform(2.3, 2.7);
    cl = r.uniform(0.20, 0.26);
  } else {
    size = 2;  // large rigid trucks, EU 96/53/EC max 12 m, 2.55 m, 4 m
    L = tn(r, 10.0, 0.8, 8.50, 12.00);
    W = tn(r, 2.50, 0.03, 2.45, 2.55);
    Hb = tn(r, 3.6, 0.2, 3.20, 4.00);
    wb = clampd(0.55 * L + r.normal(0, 0.3), 5.00, 6.50);
    R = r.uniform(0.50, 0.54);
    cab_h = r.uniform(2.8, 3.2);
    cl = r.uniform(0.24, 0.30);
  }
  const double tb = r.uniform();
  TruckBody body =
      tb < 0.5 ? TruckBody::Box : (tb < 0.8 ? TruckBody::Flatbed : (tb < 0.88 ? TruckBody::Tanker : TruckBody::Dump));
  // Wide variety: curtain-siders and tippers (high-sided, with a cab guard), more bonneted cabs.
  if (wide) {
    const double x = wide->rng.uniform();
    if (x < 0.15)
      body = TruckBody::Curtain;
    else if (x < 0.27)
      body = TruckBody::Tipper;
  }
  const bool conventional = r.chance(size == 2 ? 0.1 : 0.15) || (wide && wide->chance(0.12));
  if (wide) R *= wide->u(0.95, 1.05);
  double body_gap = 0.0;  // broad variety: further from the cab (broad_variety.cpp)
  broaden_truck(wide, &cab_h, &body_gap, &Hb);
  const double hood_len = conventional ? r.uniform(1.4, 1.9) : 0.0;
  const double cab_len = conventional ? hood_len + r.uniform(1.2, 1.6) : r.uniform(1.5, 2.2);
  const double fo = conventional ? r.uniform(0.9, 1.15) : r.uniform(0.95, 1.45);
  const bool tandem = size == 2 && r.chance(0.4);
  if (fo + wb + (tandem ? 0.7 : 0.0) > L - 0.6) wb = L - 0.6 - fo - (tandem ? 0.7 : 0.0);
  const double W_cab = std::min(W, r.uniform(1.75, 2.05) + 0.15 * size);
  const double tw = r.uniform(0.20, 0.28) + 0.02 * size;
  const double outer = 0.5 * W_cab - r.uniform(0.0, 0.06);
  const double floor_h = 2.0 * R + r.uniform(0.18, 0.45);
  Paint cab_paint = draw_paint(r, true);
  set_surfaces(b, cab_paint, r);
  Part cab = truck_cab(cab_len, W_cab, std::min(cab_h, Hb), r.uniform(0.5, 0.62), fo, R, conventional, hood_len, r);
  b.parts.push_back(cab);
  const Arch fa = add_axle(b, fo, R, tw, outer, false, 0.6, 0.05, 0.06);
  (void)fa;
  Arch ra = add_axle(b, fo + wb + (tandem ? -0.65 : 0.0), R, tw, 0.5 * W - 0.04, true, 0.6, 0.06, 0.06);
  (void)ra;
  if (tandem) add_axle(b, fo + wb + 0.65, R, tw, 0.5 * W - 0.04, true, 0.6, 0.06, 0.06);
  b.wheelbase_m = wb + (tandem ? 0.0 : 0.0);
  b.front_overhang_m = fo;
  b.rear_overhang_m = L - fo - wb - (tandem ? 0.65 : 0.0);
  // Frame rails and cross members.
  const double rail_w = 0.42 + 0.05 * size;
  const double rail_top = 2.0 * R + r.uniform(0.05, 0.15);
  b.parts.push_back(box(cab_len - 0.3, L - 0.1, -rail_w - 0.08, -rail_w, rail_top - 0.25, rail_top, Material::Metal));
  b.parts.push_back(box(cab_len - 0.3, L - 0.1, rail_w, rail_w + 0.08, rail_top - 0.25, rail_top, Material::Metal));
  // Fuel tank on the near side between the axles, battery box on the far side.
  {
    // Fuel tank on the near side between the axles (its bottom is the truck's clearance),
    // battery / tool box on the far side.
    const double tl = std::min(r.uniform(0.6, 1.1), wb - 2.0 * R - 0.2);
    const double tu0 = std::max(cab_len - 0.2, fo + 0.5 * wb - 0.5 * tl + r.uniform(-0.2, 0.2));
    const double tr = r.uniform(0.2, 0.3);
    b.parts.push_back(
        cylinder_u(tu0, tu0 + std::max(0.3, tl), -rail_w - 0.1 - tr, cl + tr + 0.02, tr, tr, Material::Metal));
    b.parts.push_back(box(tu0, tu0 + 0.5, rail_w + 0.1, rail_w + 0.55, cl + 0.05, cl + 0.45, Material::Trim));
  }
  // Rear underrun bar.
  b.parts.push_back(box(L - 0.18, L - 0.08, -0.5 * W + 0.15, 0.5 * W - 0.15, cl + 0.22, cl + 0.35, Material::Metal));
  const double body0 = cab_len + r.uniform(0.05, 0.3) + body_gap;
  const double hw = 0.5 * W;
  add_truck_body(body, TruckFrame{body0, L, hw, floor_h, rail_top, cab_h, cab_len}, r, wide, v, &Hb);
  if (wide && conventional) set_subtype(&v, Subtype::BonnetedTruck);
  if (wide && body == TruckBody::Box && !conventional && Hb > cab_h + 0.3 && wide->chance(0.35)) {
    // Roof deflector: from the cab roof up towards the box's top.
    const double top = std::min(Hb - wide->u(0.0, 0.15), cab_h + 0.8);
    b.parts.push_back(prism(
        {{cab_len - 1.0, cab_h - 0.02}, {cab_len - 0.1, cab_h - 0.02}, {cab_len - 0.1, top}, {cab_len - 0.35, top}},
        -0.5 * W_cab + 0.12, 0.5 * W_cab - 0.12, Material::Paint));
  }
  {
    const double mw = r.uniform(1.45, 1.75);
    const double reach = r.uniform(0.2, 0.3);
    const double mh = r.uniform(0.4, 0.6);
    add_mirrors(b, 0.12 + (conventional ? hood_len : 0.0), 0.5 * W_cab, mw, reach, mh, Material::Trim);
  }
  add_cabin(b, r, (conventional ? hood_len : 0.1), (conventional ? hood_len : 0.0) + 0.95, -1.0, 0.5 * W_cab - 0.08,
            0.6, conventional ? 1.5 : 1.35, std::min(cab_h, Hb), 1);
  v.colour = cab_paint.name;
  b.metal_gray = body == TruckBody::Box ? r.uniform(150, 225) : r.uniform(90, 190);
  return v;
}

Vehicle make_bus(Rng& r, Wide* wide) {
  Vehicle v;
  v.cls = static_cast<int>(VehicleClass::Bus);
  Body& b = v.body;
  const bool mini = r.chance(0.35);
  double L, W, H, wb, fo, R, cl;
  if (mini) {
    set_subtype(&v, Subtype::Minibus);  // "buseta": Chevrolet NPR/NKR bus, Sprinter/Hyundai County minibus
    L = tn(r, 7.8, 0.7, 6.50, 9.20);
    W = tn(r, 2.22, 0.1, 2.00, 2.40);
    H = tn(r, 2.85, 0.15, 2.55, 3.15);
    fo = r.uniform(1.05, 1.6);
    wb = clampd(0.52 * L + r.normal(0, 0.2), 3.40, 4.80);
    R = r.uniform(0.36, 0.42);
    cl = r.uniform(0.18, 0.26);
  } else {
    set_subtype(&v, Subtype::Bus);  // urban / intercity 2-axle buses up to the EU 13.5 m limit
    L = tn(r, 11.5, 1.0, 9.50, 13.50);
    W = tn(r, 2.50, 0.03, 2.44, 2.55);
    H = tn(r, 3.25, 0.15, 2.95, 3.60);
    fo = r.uniform(1.9, 2.7);
    wb = clampd(0.5 * L + r.normal(0, 0.3), 5.00, 7.20);
    R = r.uniform(0.47, 0.52);
    cl = r.uniform(0.22, 0.32);
  }
  if (fo + wb > L - 1.2) wb = L - 1.2 - fo;
  const bool hooded = mini && r.chance(0.25);
  const BusKind big = wide_bus_kind(wide, mini, hooded, &v, &H, &cl, &R);
  Paint paint = draw_paint(r, true);
  set_surfaces(b, paint, r);
  v.colour = paint.name;
  Part p;
  p.kind = PartKind::Shell;
  p.u0 = 0.0;
  p.u1 = L;
  ShellShape& s = p.shell;
  double belt = mini ? r.uniform(1.05, 1.3) : r.uniform(1.15, 1.45);
  if (wide && !mini) belt = big == BusKind::Coach ? wide->u(1.55, 1.95) : wide->u(0.9, 1.15);
  broaden_bus(wide, mini, &belt, &fo, &cl);
  if (fo + wb > L - 1.2) wb = L - 1.2 - fo;
  const double bumper_top = r.uniform(0.55, 0.75);
  double hood_len = 0.0;
  if (hooded) {
    hood_len = r.uniform(0.8, 1.2);
    const double hood_h = r.uniform(1.1, 1.3);
    s.top.add(0.0, bumper_top - 0.1);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.05, hood_h - 0.15);
    s.top_material.push_back(Material::Paint);
    s.top.add(hood_len, hood_h);
    s.top_material.push_back(Material::Glass);
    s.top.add(hood_len + r.uniform(0.3, 0.5), H - 0.08);
    s.top_material.push_back(Material::Paint);
  } else {
    // Flat front: a near-vertical windscreen from just above the bumper to the roof.
    double rake = r.uniform(0.05, 0.3);
    if (wide && !mini && big == BusKind::Coach) rake = wide->u(0.3, 0.7);
    s.top.add(0.0, bumper_top - 0.1);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.04, belt - 0.25);
    s.top_material.push_back(Material::Paint);
    s.top.add(0.06 + 0.1 * rake, belt - 0.1);
    s.top_material.push_back(Material::Glass);
    s.top.add(0.1 + rake, H - r.uniform(0.2, 0.35));
    s.top_material.push_back(Material::Paint);
    s.top.add(0.3 + rake, H - 0.06);
    s.top_material.push_back(Material::Paint);
  }
  s.top.add(L - 0.4, H - 0.04);
  s.top_material.push_back(Material::Paint);
  s.top.add(L - 0.05, H - 0.2);
  s.top_material.push_back(Material::Paint);
  s.top.add(L, bumper_top + 0.1);
  monotone(&s.top);
  s.glass_patches.push_back({L - 0.08, L + 0.01, belt + 0.25, H - 0.35});  // rear window
  s.bottom.add(0.0, bumper_top - 0.3);
  s.bottom.add(0.35, cl + 0.05);
  s.bottom.add(fo + 0.5 * wb, cl);
  s.bottom.add(L - 0.6, cl + 0.06);
  s.bottom.add(L, bumper_top - 0.25);
  monotone(&s.bottom);
  const double hw = 0.5 * W;
  {
    const double rf = r.uniform(0.15, 0.35);
    const double rr = r.uniform(0.1, 0.25);
    const double tf = r.uniform(0.86, 0.95);
    const double tr = r.uniform(0.9, 0.97);
    s.half_width = plan(L, hw, rf, rr, tf, tr);
  }
  s.belt.add(0.0, belt);
  s.belt.add(L, belt + r.uniform(-0.05, 0.1));
  s.tumble = r.uniform(0.02, 0.08);
  s.bevel_top = r.uniform(0.08, 0.2);
  s.bevel_bottom = 0.04;
  s.rocker_inset = 0.02;
  s.shoulder_drop = 0.04;
  s.window_frame = r.uniform(0.04, 0.08);
  // Window band with pillars every 0.9-1.6 m.
  const double pitch = r.uniform(0.9, 1.6);
  const double pillar = r.uniform(0.08, 0.18);
  for (double u = hood_len + 0.35; u + 0.4 < L - 0.3; u += pitch) {
    s.side_windows.push_back({u, std::min(u + pitch - pillar, L - 0.35)});
  }
  s.bumper_front_u = 0.1;
  s.bumper_rear_u = 0.1;
  s.bumper_top_w = bumper_top;
  s.bumper_material = Material::Trim;
  s.lamp_depth_u = 0.05;
  s.lamp_w0 = bumper_top;
  s.lamp_w1 = bumper_top + 0.2;
  const double outer = hw - r.uniform(0.02, 0.06);
  const double tw = r.uniform(0.22, 0.3);
  s.arches.push_back(add_axle(b, fo, R, tw, outer, false, 0.62, 0.06, 0.06));
  s.arches.push_back(add_axle(b, fo + wb, R, tw, outer, !mini || r.chance(0.6), 0.62, 0.06, 0.06));
  b.wheelbase_m = wb;
  b.front_overhang_m = fo;
  b.rear_overhang_m = L - fo - wb;
  b.parts.push_back(p);
  add_bus_roof(b, r, wide, mini, big, L, H, hw);
  add_bus_cabin(b, r, L, hw, belt);
  b.commercial_decals = r.chance(0.7);
  return v;
}

}  // namespace avc::sim::parts
