// Internal to the vehicle factory: the parts every family builds with (paint, boxes, wheels,
// the car shell) and the family builders (vehicles_*.cpp). Not a public interface: the tools
// use vehicle_factory.hpp.
#pragma once
#include <initializer_list>
#include <utility>

#include "vehicle_factory.hpp"

namespace avc::sim::parts {

double clampd(double x, double a, double b);
/// Truncated normal on [lo, hi].
double tn(Rng& r, double mean, double sd, double lo, double hi);

/// The wide variety's own draws (Variety::Wide). nullptr everywhere = the default simulator,
/// whose draws (and so every output byte) are those of the simulator before the wide variety.
/// The wide draws come from this separate stream so that the default stream is untouched.
struct Wide {
  Rng rng;
  double u(double a, double b) { return rng.uniform(a, b); }
  bool chance(double p) { return rng.chance(p); }
  /// Variety::Broad: the wide variety plus these further body-shape draws (broad_variety.cpp),
  /// from a third stream so that the wide stream is untouched. nullptr for the wide variety.
  Rng* broad = nullptr;
};

/// A truncated normal (mean, sd, lo, hi).
struct Dist {
  double mean, sd, lo, hi;
  double draw(Rng& r) const { return tn(r, mean, sd, lo, hi); }
};
/// A subtype's row of its family's data table (default and wide-only subtypes): the overall
/// dimensions, the wheelbase as a fraction of the length (clamped), the wheel radius.
struct SubtypeRow {
  Subtype kind;
  double t_max;  ///< the row is drawn for a class draw t < t_max (rows in order; shares = steps)
  Dist length, width, height;
  double wb_frac, wb_sd, wb_lo, wb_hi;  ///< wheelbase = clamp(wb_frac L + N(0, wb_sd), lo, hi)
  double r_lo, r_hi;                    ///< wheel radius (m), uniform; r_hi = 0: drawn elsewhere
};
/// The first row with t < t_max (the last row if none).
const SubtypeRow& row_for(const SubtypeRow* rows, int n, double t);
/// L, W, H, wheelbase and (if the row has one) the wheel radius of a car-like geometry, drawn in
/// that order from r.
struct CarGeom;
void apply_row(const SubtypeRow& row, CarGeom* g, Rng& r);
/// Draws t, picks row_for(t), names the vehicle's subtype and applies the row.
void draw_subtype(const SubtypeRow* rows, int n, Vehicle* v, CarGeom* g, Rng& r);

struct Paint {
  const char* name;
  double rho, gloss, gray;
};

enum class Rear { Hatch, Notch, Box };

struct CarGeom {
  double L = 4.5, W = 1.8, H = 1.45, cl = 0.15;
  double u_start = 0.0;       // where the shell begins (bull bar in front)
  double fo = 0.9, wb = 2.6;  // front overhang, wheelbase
  double R = 0.30, tw = 0.2, wheel_inset = 0.03, rim_ratio = 0.62, rim_inset = 0.04;
  double bumper_bot_f = 0.25, bumper_bot_r = 0.30;
  double nose_h = 0.5, hood_front_h = 0.7, hood_len = 1.1, cowl_h = 0.95;
  double ws_len = 0.85, roof_end = 3.2, crown = 0.03;
  Rear rear = Rear::Notch;
  double rear_glass_run = 0.6, deck_h = 1.05, tail_h = 0.6;
  double belt_h = 0.92, belt_rise = 0.05;
  double tumble = 0.35, bevel_top = 0.05, bevel_bottom = 0.06, rocker = 0.03, shoulder = 0.10;
  double round_f = 0.45, round_r = 0.35, taper_f = 0.76, taper_r = 0.84;
  int windows = 2;            // side window count behind the A pillar
  bool cargo_panels = false;  // van without rear side windows
  bool rear_face_glass = false;
  bool unpainted_bumpers = false;
  Material roof_material = Material::Paint;
  double arch_gap = 0.04;
};

Paint draw_paint(Rng& r, bool commercial);
void set_surfaces(Body& b, const Paint& p, Rng& r);

Part box(double u0, double u1, double v0, double v1, double w0, double w1, Material m, double bevel = 0.0);
Part interior_box(double u0, double u1, double v0, double v1, double w0, double w1, Material m);
Part ellipsoid(double cu, double cv, double cw, double ru, double rv, double rw, Material m, bool interior = false);
Part cylinder_u(double u0, double u1, double cv, double cw, double rv, double rw, Material m);
/// A convex (u, w) polygon (given in any winding) extruded over [v0, v1].
Part prism(std::initializer_list<std::pair<double, double>> uw, double v0, double v1, Material m,
           bool interior = false);
/// A thick segment (tube, limb) from (ua, wa) to (ub, wb) in the (u, w) plane, thickness t.
Part limb(double ua, double wa, double ub, double wb, double t, double v0, double v1, Material m);
Part wheel(double u, double R, double v0, double v1, bool outer_positive, double rim_ratio, double inset);
/// Near and far wheel of one axle (dual: an inner pair too); returns the arch to cut.
Arch add_axle(Body& b, double u, double R, double tw, double outer, bool dual, double rim_ratio, double inset,
              double arch_gap);
Profile plan(double L, double hw, double round_f, double round_r, double taper_f, double taper_r, double u_start = 0.0);
void monotone(Profile* p);
void add_mirrors(Body& b, double u, double hw, double w, double reach, double height, Material m);
void add_cabin(Body& b, Rng& r, double u_dash, double u_front_seat, double u_rear_seat, double hw, double floor_w,
               double belt, double roof, int max_rows);
/// Builds the shell and wheels; returns the shell's index in b.parts.
std::size_t build_car(Body& b, const CarGeom& g, Rng& r);
void add_underbody(Body& b, const CarGeom& g, Rng& r);

/// Wide variety on a car-like geometry: bonnet length and slope, windscreen and rear-window
/// rake, roof curve, front overhang, wheel size and arch, side-glass fraction, tumblehome
/// (ranges in docs/simulator.md, "Shape variety").
void vary_car(CarGeom* g, Wide& w);
/// Wide variety's accessories on a car-like roof: bars, a roof box or a ladder rack.
void add_roof_equipment(Body& b, Wide& w, double u0, double u1, double hw, double roof_h, double max_h,
                        bool commercial);

/// Broad variety (wide->broad set; broad_variety.cpp, ranges in docs/simulator.md, "Broad
/// variety"): further body-shape draws on a hatchback's, SUV's or van's car-like geometry, drawn
/// after vary_car; no-op for other classes and for the wide variety.
void broaden_car(int cls, CarGeom* g, Wide* wide);
/// Broad variety on a rigid truck: cab height, cab-to-body gap and body height against the cab.
void broaden_truck(Wide* wide, double* cab_h, double* body_gap, double* Hb);
/// Broad variety on a full-size bus: beltline, front overhang and clearance.
void broaden_bus(Wide* wide, bool mini, double* belt, double* fo, double* cl);

// Family builders (wide = nullptr: the default variety).
Vehicle make_hatchback(Rng& r, Wide* wide);
Vehicle make_sedan(Rng& r, Wide* wide);
Vehicle make_suv(Rng& r, Wide* wide);
Vehicle make_jeep(Rng& r, Wide* wide);
Vehicle make_pickup(Rng& r, Wide* wide);
Vehicle make_van(Rng& r, Wide* wide);
Vehicle make_truck(Rng& r, Wide* wide);
Vehicle make_bus(Rng& r, Wide* wide);
Vehicle make_bike(Rng& r, Wide* wide);

}  // namespace avc::sim::parts
