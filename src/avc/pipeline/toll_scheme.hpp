// Toll schemes: a small table mapping body class, axles, trailer and height over the first axle
// to a toll class (docs/toll.md; shipped tables tools/avcd/dist/toll/). Parsed once at start-up
// from text (the caller reads the file); classify() is a bounded scan of fixed arrays, no heap.
//
//   scheme,NAME                            the scheme's name (events' toll_scheme)
//   class,NAME,CODE                        a toll class and its GPIO code (1..255)
//   rule,CLASS,BODIES,AXLES,TRAILER,HOFA   first matching rule wins
//   unclassifiable,CLASS                   when no rule matches
//
// BODIES: body classes joined by '|' (bike bus truck jeep van hatchback pickup sedan suv
// unknown) or '*'; AXLES and HOFA (height over the first axle, m): N, LO-HI, LO+ or '*';
// TRAILER: yes, no or '*'. '#' starts a comment; blank lines are ignored.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "avc/common/status.hpp"
#include "avc/pipeline/event.hpp"

namespace avc::pipeline {

inline constexpr std::size_t kMaxTollClasses = 16;
inline constexpr std::size_t kMaxTollRules = 64;

struct TollClass {
  FixedString<16> name;
  std::uint8_t code = 0;  ///< GPIO class code (gpio.code = toll)
};

struct TollRule {
  std::uint8_t toll_class = 0;  ///< index into TollScheme::classes
  std::uint16_t bodies = 0;     ///< bit c: body class c; bit kNumClasses: unknown
  std::uint16_t axles_lo = 0, axles_hi = 0xFFFF;
  std::int8_t trailer = -1;  ///< -1 any, 0 no, 1 yes (either kind), 2 semi, 3 towed
  float hofa_lo_m = -1e30f, hofa_hi_m = 1e30f;
};

struct TollScheme {
  FixedString<24> name;
  std::array<TollClass, kMaxTollClasses> classes{};
  std::size_t n_classes = 0;
  std::array<TollRule, kMaxTollRules> rules{};
  std::size_t n_rules = 0;
  int unclassifiable = -1;  ///< class index
  bool loaded() const { return unclassifiable >= 0; }
};

/// Parses a table. @return Ok, or InvalidArgument with `error` = "line N: cause" (the caller
/// adds the file name), `*out` then unusable.
Status parse_toll_scheme(std::string_view text, TollScheme* out, std::span<char> error);

/// The toll class index for a vehicle (a NaN height matches only '*' heights).
/// trailer: none, towed behind a tow bar, or a semitrailer on a fifth wheel.
enum class TrailerKind : std::uint8_t { None = 0, Towed, Semi };
int toll_class_of(const TollScheme& s, int body_class_id, unsigned axles, TrailerKind trailer,
                  float height_over_first_axle_m);
/// The same with a trailer of the towed kind (true) or none.
inline int toll_class_of(const TollScheme& s, int body_class_id, unsigned axles, bool trailer,
                         float height_over_first_axle_m) {
  return toll_class_of(s, body_class_id, axles, trailer ? TrailerKind::Towed : TrailerKind::None,
                       height_over_first_axle_m);
}

/// Fills e.toll_class and e.toll_scheme from e's class, axles, trailer and height.
/// @return the toll class's GPIO code.
std::uint8_t apply_toll_scheme(const TollScheme& s, Event* e);

}  // namespace avc::pipeline
