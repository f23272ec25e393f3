// Vehicles of the nine classes (and pedestrians), drawn from per-class distributions of real
// dimensions. Sources and the tables are in docs/simulator.md.
#pragma once
#include <string>

#include "body.hpp"
#include "rng.hpp"

namespace avc::sim {

/// Class ids, in the order of avc::kClassNames (src/avc/common/geometry.hpp).
enum class VehicleClass : int { Bike = 0, Bus, Truck, Jeep, Van, Hatchback, Pickup, Sedan, Suv };

/// Documented per-class ranges of the overall dimensions (metres). Every drawn vehicle lies
/// inside them (tests/sim checks it over hundreds of draws); subtypes overlap across classes.
struct ClassSpec {
  const char* name;
  double length[2];
  double width[2];   ///< body width without mirrors (bike: handlebar/mirror span or rider)
  double height[2];  ///< overall, including roof equipment (bike: rider's helmet)
  double wheelbase[2];
  double clearance[2];
};
const ClassSpec& class_spec(int cls);

/// The subtypes the simulator draws (docs/simulator.md, "Vehicle dimensions", "Shape variety"):
/// the code decides on these; the truth's subtype label is subtype_name() plus modifiers.
enum class Subtype : std::uint8_t {
  Bicycle,
  BonnetedTruck,
  BoxTruck,
  BoxySuv,
  Bus,
  CityHatchback,
  ClassicJeep,
  CompactCrossover,
  CompactHatchback,
  CompactJeep,
  CompactPickup,
  CompactSedan,
  CoupeSuv,
  CurtainsiderTruck,
  DoubleCabPickup,
  DumpTruck,
  ExtendedCabPickup,
  FastbackSedan,
  FullsizeSedan,
  HotHatchback,
  IntercityCoach,
  LargeMotorcycle,
  LargeSuv,
  LargeVan,
  MediumVan,
  Microvan,
  MidsizeSedan,
  MidsizeSuv,
  Minibus,
  MinibusBonneted,
  Motorcycle,
  OffroadJeep,
  Scooter,
  SingleCabPickup,
  SmallVan,
  StakeTruck,
  StationWagon,
  TankerTruck,
  TipperTruck,
  TractorSemitrailer,
  UrbanLowfloorBus
};
/// The subtype's name in truth.json ("station_wagon", "box_truck", ...).
const char* subtype_name(Subtype s);

/// A drawn vehicle.
struct Vehicle {
  int cls = 0;
  Subtype kind = Subtype::Bicycle;  ///< what the code compares (always set by the class's draw)
  std::string subtype;              ///< the truth's label: subtype_name(kind), then modifiers ("_3door",
                                    ///< "_softtop", "_canopy", "+trailer", ...)
  std::string colour;               ///< paint colour name
  Body body;
};

/// Shape variety (docs/simulator.md, "Shape variety"). Default: the subtypes and distributions
/// the simulator always had (same bytes for the same seed). Wide: more subtypes per class,
/// continuous body-shape parameters per subtype, roof equipment, glass reflectance.
/// Broad: the wide variety plus further body-shape parameters for hatchbacks, SUVs, vans, trucks
/// and buses and a wider installation draw (docs/simulator.md, "Broad variety").
enum class Variety { Default, Wide, Broad };
/// "default" / "wide" / "broad"; nullptr for an unknown name.
const char* variety_name(Variety v);

/// Sets the vehicle's subtype and its label.
inline void set_subtype(Vehicle* v, Subtype s) {
  v->kind = s;
  v->subtype = subtype_name(s);
}
bool parse_variety(const char* s, Variety* out);

/// Draws a vehicle of class `cls` (0..8). Draws outside the class ranges are redrawn;
/// `attempts` (optional) receives the number of draws it took.
Vehicle make_vehicle(int cls, Rng& rng, int* attempts = nullptr, Variety variety = Variety::Default);

/// A pedestrian (walking posture frozen at a random gait phase).
Body make_pedestrian(Rng& rng);

/// A plain box (test target): length x width x height, bottom at `clearance`, matte with
/// reflectivity rho, no glass, no wheels.
Body make_test_box(double length_m, double width_m, double height_m, double clearance_m, double rho);

}  // namespace avc::sim
