#include "config.hpp"

#include "toll.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <type_traits>

#include "avc/pipeline/event.hpp"

namespace avcd {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double* out) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_int(std::string_view s, long long* out) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  long long v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) return false;
  *out = v;
  return true;
}

std::string fmt_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string range_text(double lo, double hi) {
  // Appends, not operator+ chains: GCC 12 -O3 warns (-Wrestrict, a false positive) on those.
  std::string s = "[";
  s += fmt_double(lo);
  s += ", ";
  s += fmt_double(hi);
  s += "]";
  return s;
}

std::vector<std::string_view> split_list(std::string_view s) {
  std::vector<std::string_view> items;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == ',') {
      items.push_back(trim(s.substr(start, i - start)));
      start = i + 1;
    }
  }
  return items;
}

template <class Real>
ConfigKey key_real(std::string sec, std::string name, std::string unit, std::string doc, Real& f, double lo,
                   double hi) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, lo, hi](std::string_view v) -> std::string {
    double x = 0;
    if (!parse_double(v, &x)) return "not a number";
    if (x < lo || x > hi) return "out of range " + range_text(lo, hi);
    f = static_cast<Real>(x);
    return "";
  };
  k.get = [&f] {
    if constexpr (std::is_same_v<Real, float>) {
      char buf[32];
      const auto r = std::to_chars(buf, buf + sizeof buf, f);  // shortest float form: 0.15, not 0.15000000596
      return std::string(buf, r.ptr);
    } else {
      return fmt_double(f);
    }
  };
  return k;
}

template <class Int>
ConfigKey key_int(std::string sec, std::string name, std::string unit, std::string doc, Int& f, long long lo,
                  long long hi) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, lo, hi](std::string_view v) -> std::string {
    long long x = 0;
    if (!parse_int(v, &x)) return "not an integer";
    if (x < lo || x > hi) return "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    f = static_cast<Int>(x);
    return "";
  };
  k.get = [&f] { return std::to_string(f); };
  return k;
}

/// Integers from a fixed set (baud rates, angles).
template <class Int>
ConfigKey key_int_choice(std::string sec, std::string name, std::string unit, std::string doc, Int& f,
                         std::vector<long long> choices) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, choices](std::string_view v) -> std::string {
    long long x = 0;
    std::string list;
    for (long long c : choices) list += (list.empty() ? "" : ", ") + std::to_string(c);
    if (!parse_int(v, &x)) return "not an integer (one of " + list + ")";
    if (std::find(choices.begin(), choices.end(), x) == choices.end()) return "not one of " + list;
    f = static_cast<Int>(x);
    return "";
  };
  k.get = [&f] { return std::to_string(f); };
  return k;
}

/// A byte count with an optional K, M or G suffix (powers of 1024).
ConfigKey key_bytes(std::string sec, std::string name, std::string doc, std::uint64_t& f, std::uint64_t lo,
                    std::uint64_t hi) {
  ConfigKey k{std::move(sec), std::move(name), "bytes", std::move(doc), {}, {}};
  k.set = [&f, lo, hi](std::string_view v) -> std::string {
    v = trim(v);
    std::uint64_t mult = 1;
    if (!v.empty()) {
      const char c = v.back();
      if (c == 'K' || c == 'k') mult = 1ull << 10;
      if (c == 'M' || c == 'm') mult = 1ull << 20;
      if (c == 'G' || c == 'g') mult = 1ull << 30;
      if (mult != 1) v.remove_suffix(1);
    }
    long long x = 0;
    if (!parse_int(v, &x) || x < 0) return "not a byte count (an integer, optionally with K, M or G)";
    const std::uint64_t bytes = static_cast<std::uint64_t>(x) * mult;
    if (bytes < lo || bytes > hi) return "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "] bytes";
    f = bytes;
    return "";
  };
  k.get = [&f] {
    if (f != 0 && f % (1ull << 20) == 0) return std::to_string(f >> 20) + "M";
    if (f != 0 && f % (1ull << 10) == 0) return std::to_string(f >> 10) + "K";
    return std::to_string(f);
  };
  return k;
}

ConfigKey key_bool(std::string sec, std::string name, std::string doc, bool& f) {
  ConfigKey k{std::move(sec), std::move(name), "", std::move(doc), {}, {}};
  k.set = [&f](std::string_view v) -> std::string {
    v = trim(v);
    if (v == "true" || v == "yes" || v == "on" || v == "1") {
      f = true;
      return "";
    }
    if (v == "false" || v == "no" || v == "off" || v == "0") {
      f = false;
      return "";
    }
    return "not a boolean (true/false, yes/no, on/off, 1/0)";
  };
  k.get = [&f] { return std::string(f ? "true" : "false"); };
  return k;
}

ConfigKey key_string(std::string sec, std::string name, std::string doc, std::string& f) {
  ConfigKey k{std::move(sec), std::move(name), "", std::move(doc), {}, {}};
  k.set = [&f](std::string_view v) -> std::string {
    v = trim(v);
    if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
    if (v.empty()) return "empty";
    f = std::string(v);
    return "";
  };
  k.get = [&f] { return f; };
  return k;
}

/// A path that may be empty (empty = the feature is off).
ConfigKey key_optional_path(std::string sec, std::string name, std::string doc, std::string& f) {
  ConfigKey k = key_string(std::move(sec), std::move(name), std::move(doc), f);
  auto set = k.set;
  k.set = [&f, set](std::string_view v) -> std::string {
    v = trim(v);
    if (v.empty() || v == "\"\"") {
      f.clear();
      return "";
    }
    return set(v);
  };
  return k;
}

ConfigKey key_enum(std::string sec, std::string name, std::string doc, std::string& f,
                   std::vector<std::string> choices) {
  ConfigKey k{std::move(sec), std::move(name), "", std::move(doc), {}, {}};
  k.set = [&f, choices](std::string_view v) -> std::string {
    v = trim(v);
    for (const auto& c : choices)
      if (v == c) {
        f = c;
        return "";
      }
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    return "not one of " + list;
  };
  k.get = [&f] { return f; };
  return k;
}

/// A real in [lo, hi], or `word` (stored as -1): a value that may defer to another source.
ConfigKey key_real_or(std::string sec, std::string name, std::string unit, std::string doc, float& f, double lo,
                      double hi, std::string word) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, lo, hi, word](std::string_view v) -> std::string {
    double x = 0;
    if (trim(v) == word)
      x = -1.0;
    else if (!parse_double(v, &x))
      return "not a number nor '" + word + "'";
    if (x != -1.0 && (x < lo || x > hi)) return "out of range " + range_text(lo, hi) + " (or -1 or '" + word + "')";
    f = static_cast<float>(x);
    return "";
  };
  k.get = [&f, word] {
    if (f < 0.f) return word;
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, f);
    return std::string(buf, r.ptr);
  };
  return k;
}

ConfigKey key_int_list(std::string sec, std::string name, std::string unit, std::string doc, std::vector<int>& f,
                       std::size_t min_n, std::size_t max_n, int lo, int hi) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, min_n, max_n, lo, hi](std::string_view v) -> std::string {
    const auto items = split_list(trim(v));
    if (items.size() < min_n || items.size() > max_n)
      return "needs " + std::to_string(min_n) + " to " + std::to_string(max_n) + " comma-separated integers, got " +
             std::to_string(items.size());
    std::vector<int> out;
    for (auto item : items) {
      long long x = 0;
      if (!parse_int(item, &x)) return "item '" + std::string(item) + "' is not an integer";
      if (x < lo || x > hi)
        return "item " + std::to_string(x) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
      out.push_back(static_cast<int>(x));
    }
    f = out;
    return "";
  };
  k.get = [&f] {
    std::string s;
    for (int x : f) s += (s.empty() ? "" : ", ") + std::to_string(x);
    return s;
  };
  return k;
}

template <std::size_t N>
ConfigKey key_int_array(std::string sec, std::string name, std::string unit, std::string doc, std::array<int, N>& f,
                        int lo, int hi) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, lo, hi](std::string_view v) -> std::string {
    const auto items = split_list(trim(v));
    if (items.size() != N)
      return "needs " + std::to_string(N) + " comma-separated integers, got " + std::to_string(items.size());
    std::array<int, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      long long x = 0;
      if (!parse_int(items[i], &x)) return "item '" + std::string(items[i]) + "' is not an integer";
      if (x < lo || x > hi)
        return "item " + std::to_string(x) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
      out[i] = static_cast<int>(x);
    }
    f = out;
    return "";
  };
  k.get = [&f] {
    std::string s;
    for (int x : f) s += (s.empty() ? "" : ", ") + std::to_string(x);
    return s;
  };
  return k;
}

template <std::size_t N>
ConfigKey key_double_array(std::string sec, std::string name, std::string unit, std::string doc,
                           std::array<double, N>& f, double lo, double hi) {
  ConfigKey k{std::move(sec), std::move(name), std::move(unit), std::move(doc), {}, {}};
  k.set = [&f, lo, hi](std::string_view v) -> std::string {
    const auto items = split_list(trim(v));
    if (items.size() != N)
      return "needs " + std::to_string(N) + " comma-separated numbers, got " + std::to_string(items.size());
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      if (!parse_double(items[i], &out[i])) return "item '" + std::string(items[i]) + "' is not a number";
      if (out[i] < lo || out[i] > hi) return "item " + fmt_double(out[i]) + " out of range " + range_text(lo, hi);
    }
    f = out;
    return "";
  };
  k.get = [&f] {
    std::string s;
    for (double x : f) s += (s.empty() ? "" : ", ") + fmt_double(x);
    return s;
  };
  return k;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// A named value of any type (enums, mapped booleans).
template <class T>
ConfigKey key_named(std::string sec, std::string name, std::string doc, T& f,
                    std::vector<std::pair<std::string, T>> choices) {
  ConfigKey k{std::move(sec), std::move(name), "", std::move(doc), {}, {}};
  k.set = [&f, choices](std::string_view v) -> std::string {
    v = trim(v);
    for (const auto& [n, val] : choices)
      if (v == n) {
        f = val;
        return "";
      }
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c.first;
    return "not one of " + list;
  };
  k.get = [&f, choices] {
    for (const auto& [n, val] : choices)
      if (f == val) return n;
    return std::string("?");
  };
  return k;
}

const char* const kSections[] = {"serial", "scanner", "lane", "front_end", "features", "model",
                                 "camera", "speed",   "gpio", "events",    "status",   "queues",
                                 "record", "uplink",  "toll", "weather",   "standing", "companion",
                                 "axles",  "trailer"};

using LineMap = std::map<std::string, int>;

void add_error(std::vector<ConfigError>* errors, const std::string& source, const LineMap& lines,
               const std::string& key, const std::string& value, const std::string& reason) {
  const auto it = lines.find(key);
  errors->push_back({source, it == lines.end() ? 0 : it->second, key, value, reason});
}

/// The key a stage's validate() message is about: the first "section.key" whose field name
/// appears in the message (the stages name their fields), else the section itself.
std::string key_for_message(AvcdConfig& scratch, const std::string& section, const std::string& msg) {
  std::string best;
  for (const auto& k : config_keys(scratch))
    if (k.section == section && msg.find(k.name) != std::string::npos && k.name.size() > best.size()) best = k.name;
  return best.empty() ? section : section + "." + best;
}

void validate_impl(const AvcdConfig& c, const std::string& source, const LineMap& lines,
                   std::vector<ConfigError>* errors) {
  auto err = [&](const std::string& key, const std::string& value, const std::string& reason) {
    add_error(errors, source, lines, key, value, reason);
  };
  AvcdConfig scratch;
  const auto& d = c.driver;
  if (d.resolution_cdeg == 25 && d.angle_deg != 100)
    err("serial.resolution_cdeg", "25", "0.25 deg resolution needs serial.angle_deg = 100");
  if (d.backoff_initial_ms > d.backoff_max_ms)
    err("serial.backoff_initial_ms", std::to_string(d.backoff_initial_ms),
        "larger than serial.backoff_max_ms (" + std::to_string(d.backoff_max_ms) + ")");

  // The front end's own checks (layout, pose, calibration, lane, segmentation, capacities).
  if (const char* why = c.front_end.validate()) {
    const std::string msg = why;
    const bool own = msg.rfind("axles:", 0) == 0 || msg.rfind("trailer:", 0) == 0;  // [axles], [trailer]
    std::string key = key_for_message(scratch, own ? msg.substr(0, msg.find(':')) : "front_end", msg);
    if (key == "front_end") key = key_for_message(scratch, "scanner", msg);
    if (key == "scanner") key = key_for_message(scratch, "lane", msg);
    for (const char* hard : {"weather", "standing", "companion"}) {  // the hard cases' own sections
      const std::string k2 = key.find('.') == std::string::npos ? key_for_message(scratch, hard, msg) : key;
      if (k2.find('.') != std::string::npos) key = k2;
    }
    err(key, "", msg);
  }
  if (c.front_end.segmenter.start_scans > c.front_end.capacity.max_scans_per_vehicle)
    err("front_end.start_scans", std::to_string(c.front_end.segmenter.start_scans),
        "larger than front_end.max_scans_per_vehicle");
  if (c.features.fpfh.radius_m <= c.features.normals.radius_m)
    err("features.fpfh_radius_m", fmt_double(c.features.fpfh.radius_m),
        "must exceed features.normal_radius_m (" + fmt_double(c.features.normals.radius_m) + ")");

  const auto& r = c.camera.roi_px;
  const std::string roi =
      std::to_string(r[0]) + ", " + std::to_string(r[1]) + ", " + std::to_string(r[2]) + ", " + std::to_string(r[3]);
  if ((c.camera.width_px == 0) != (c.camera.height_px == 0))
    err("camera.width_px", std::to_string(c.camera.width_px),
        "width and height must both be 0 (the device's current size) or both set");
  if ((r[2] == 0) != (r[3] == 0))
    err("camera.roi_px", roi, "w and h must both be 0 (whole frame) or both positive");
  else if (r[2] > 0 && c.camera.width_px > 0 && (r[0] + r[2] > c.camera.width_px || r[1] + r[3] > c.camera.height_px))
    err("camera.roi_px", roi,
        "extends outside the " + std::to_string(c.camera.width_px) + "x" + std::to_string(c.camera.height_px) +
            " image");

  const auto& s = c.speed;
  if (s.configured_speed_mps < s.min_speed_mps || s.configured_speed_mps > c.front_end.registration.max_speed_mps)
    err("speed.fallback_mps", fmt_double(s.configured_speed_mps),
        "outside [speed.min_mps, front_end.max_speed_mps] = " +
            range_text(s.min_speed_mps, c.front_end.registration.max_speed_mps));

  if (c.gpio.backend != "none") {
    // Class code = class id + 1 (1..9; 0 = unknown), so at least 4 bits.
    if (c.gpio.class_lines.size() < 4) err("gpio.class_lines", "", "needs at least 4 lines to code 9 classes");
    char why[320];
    avc::hal::GpioConfig hw = c.gpio.hw;
    hw.chip = c.gpio.chip.c_str();
    if (avc::hal::validate_gpio_config(hw, why) != avc::Status::Ok) {
      // The HAL names its own field ("gpio.strobe_line: ..."); map class_code_lines[i] to ours.
      std::string msg = why;
      std::string key = msg.substr(0, msg.find(':'));
      if (key.rfind("gpio.class_code", 0) == 0) key = "gpio.class_lines";
      if (key == "gpio.vehicle_present_line") key = "gpio.present_line";
      if (key == "gpio.strobe_width_ms") key = "gpio.strobe_ms";
      err(key, "", msg);
    }
  }

  if (!c.toll.table.empty()) {
    avc::pipeline::TollScheme scheme;
    const std::string why = avcd::load_toll_table(c.toll.table, &scheme);
    if (!why.empty()) err("toll.table", c.toll.table, why);
    for (std::size_t i = 0; why.empty() && i < scheme.n_classes; ++i)
      if (c.gpio.code == "toll" && c.gpio.backend != "none" &&
          scheme.classes[i].code >= (1u << std::min<std::size_t>(c.gpio.class_lines.size(), 8)))
        err("gpio.class_lines", "", "too few lines for toll class code " + std::to_string(scheme.classes[i].code));
  }
  if (c.gpio.code == "toll" && c.toll.table.empty()) err("gpio.code", "toll", "needs toll.table");

  if (!c.record.dir.empty() && c.record.frames && !c.camera.enabled)
    err("record.frames", "true", "needs camera.enabled = true");

  for (const auto& u : uplink_check(c.uplink)) err("uplink." + u.key, u.value, u.reason);
  if (c.events.rotate_bytes < 4 * avc::pipeline::kMaxEventJsonBytes)
    err("events.rotate_bytes", std::to_string(c.events.rotate_bytes),
        "below 4 events (" + std::to_string(4 * avc::pipeline::kMaxEventJsonBytes) + " bytes)");
}

}  // namespace

AvcdConfig::AvcdConfig() {
  speed.rescale_with_laser = true;  // avcd: the laser's far side sets the camera's scale
  finalize_config(this);
}

void finalize_config(AvcdConfig* c) {
  c->front_end.layout.angle_deg = c->driver.angle_deg;
  c->front_end.layout.resolution_cdeg = c->driver.resolution_cdeg;
  c->front_end.range.measuring_mode = c->driver.measuring_mode;
  // The front end's own fallback is used only if the speed source has no answer at all; the
  // camera source falls back to the same configured speed first.
  c->front_end.registration.fallback_speed_mps = c->speed.configured_speed_mps;
  c->front_end.registration.min_speed_mps = c->speed.min_speed_mps;
  c->gpio.hw.class_code_bits =
      static_cast<std::uint8_t>(std::min<std::size_t>(c->gpio.class_lines.size(), avc::hal::kMaxClassCodeLines));
  c->gpio.hw.class_code_lines.fill(-1);
  for (std::size_t i = 0; i < c->gpio.hw.class_code_bits; ++i) c->gpio.hw.class_code_lines[i] = c->gpio.class_lines[i];
  c->gpio.hw.chip = "gpiochip0";  // set to the chip string at open (the string lives in GpioSettings)
}

std::string ConfigError::to_string() const {
  std::string s = source;
  if (line > 0) s += ":" + std::to_string(line);
  s += ": ";
  if (!key.empty()) s += key + (value.empty() ? std::string() : " = '" + value + "'") + ": ";
  s += reason;
  return s;
}

/// [weather], [standing], [companion]: the front end's rules for the lane's hard cases
/// (docs/cloud.md, "The lane's hard cases"; docs/avcd.md lists them).
void add_hard_case_keys(std::vector<ConfigKey>& k, avc::cloud::FrontEndConfig& fe) {
  auto& w = fe.robust;
  auto& rp = fe.repair;
  k.push_back(key_bool("weather", "drop_isolated",
                       "a foreground beam without a foreground neighbour is ignored (a raindrop, a snowflake)",
                       w.drop_isolated));
  k.push_back(key_int("weather", "neighbour_beams", "beams", "how many beams either side count as neighbours",
                      w.neighbour_beams, 1, 20));
  k.push_back(key_real("weather", "max_range_gap_m", "m", "a neighbour's range must be this close", w.max_range_gap_m,
                       0.01, 2.0));
  k.push_back(key_bool("weather", "adapt_clear",
                       "scale front_end.clear_fraction by the road visibility measured on idle scans", w.adapt_clear));
  k.push_back(key_real("weather", "visibility_reference", "", "road visibility at or above which nothing is scaled",
                       w.visibility_reference, 0.05, 1.0));
  k.push_back(key_real("weather", "visibility_rate", "", "weight of an idle scan in the visibility's running mean",
                       w.visibility_rate, 0.0, 1.0));
  k.push_back(key_real("weather", "min_clear_fraction", "", "the scaled clear fraction never goes below this",
                       w.min_clear_fraction, 0.0, 1.0));
  k.push_back(key_real("weather", "isolated_per_scan", "beams",
                       "idle scans averaging this many isolated beams mean rain or snow: vehicles then get the "
                       "cloud filter and repair; 0 always",
                       w.weather_isolated_per_scan, 0.0, 1000.0));
  k.push_back(key_int("weather", "cloud_min_neighbours", "beams",
                      "in weather, a cloud point needs this many neighbours (within neighbour_beams)",
                      w.cloud_min_neighbours, 0, 40));
  k.push_back(key_real("weather", "cloud_near_range_m", "m",
                       "... nearer than this to the scanner; farther, cloud_min_neighbours_far",
                       w.cloud_near_range_m, 0.0, 100.0));
  k.push_back(key_int("weather", "cloud_min_neighbours_far", "beams", "the neighbours a farther cloud point needs",
                      w.cloud_min_neighbours_far, 0, 40));
  k.push_back(
      key_bool("weather", "repair",
               "in weather, replace a vehicle's particle returns (and, with repair_dropouts, its dropouts) by the "
               "surface around them, and drop returns seen in one scan only",
               rp.enabled));
  k.push_back(key_real("weather", "repair_pair_gap_m", "m",
                       "the two cells either side of a cell (beams or scans) must agree within this", rp.max_pair_gap_m,
                       0.001, 1.0));
  k.push_back(key_real("weather", "repair_outlier_m", "m",
                       "a cell nearer than their mean by more than this is a particle", rp.outlier_m, 0.001, 2.0));
  k.push_back(key_bool("weather", "repair_dropouts", "an invalid cell between two such cells takes their mean",
                       rp.fill_dropouts));
  k.push_back(key_int("weather", "repair_temporal_beams", "beams",
                      "in weather, a return not seen again within this many beams in the scan before or after is "
                      "dropped (a particle); 0 off",
                      rp.temporal_beams, 0, 20));
  k.push_back(
      key_real("weather", "repair_temporal_gap_m", "m", "... within this range of it", rp.temporal_gap_m, 0.001, 2.0));
  k.push_back(key_int("weather", "repair_surface_run_beams", "beams",
                      "... unless it lies on a run of this many beams of its scan (a surface); 0 off",
                      rp.surface_run_beams, 0, 40));
  auto& rv = fe.reversal;
  k.push_back(key_bool("standing", "reversal",
                       "flag a vehicle that stops in the plane and backs out (event \"reversed\": true)", rv.enabled));
  k.push_back(key_int("standing", "reversal_stop_scans", "scans", "rows standing still that make a stop",
                      rv.min_stop_scans, 1, 10000));
  k.push_back(key_real("standing", "reversal_match_m", "m",
                       "rows after the stop must match rows before it within this mean distance", rv.max_match_m, 0.001,
                       1.0));
  k.push_back(key_real("standing", "reversal_correlation", "",
                       "... in the reverse order: correlation of their order at most this", rv.max_rank_correlation,
                       -1.0, 1.0));
  auto& st = fe.stationary;
  k.push_back(key_bool("standing", "enabled",
                       "hold absorption and skip repeated scans of a vehicle standing in "
                       "the plane",
                       st.enabled));
  k.push_back(key_real("standing", "change_m", "m", "a beam moved when its range changed more than this", st.change_m,
                       0.001, 1.0));
  k.push_back(key_real("standing", "max_changed_fraction", "", "a scan is static with at most this share moved",
                       st.max_changed_fraction, 0.0, 1.0));
  k.push_back(key_int("standing", "keep_scans", "scans", "static scans stored before the rest are skipped",
                      st.keep_scans, 1, 100000000));
  k.push_back(key_int("standing", "end_scans", "scans", "consecutive moved scans that end a static run", st.end_scans,
                      1, 100000));
  k.push_back(key_int("standing", "max_hold_scans", "scans", "absorption held at most this long while static",
                      st.max_hold_scans, 0, 100000000));
  k.push_back(key_int("standing", "min_moving_scans", "scans",
                      "absorption is held only for an object that moved this many scans before it stood",
                      st.min_moving_scans, 0, 100000));
  auto& cp = fe.companion;
  k.push_back(
      key_bool("companion", "enabled", "remove a pedestrian's or cyclist's points beside a vehicle", cp.enabled));
  k.push_back(key_real("companion", "bin_m", "m", "histogram bin across the lane", cp.bin_m, 0.01, 1.0));
  k.push_back(key_int("companion", "min_bin_points", "points", "bins with fewer points count as empty",
                      cp.min_bin_points, 1, 100000));
  k.push_back(
      key_real("companion", "min_gap_m", "m", "empty width between two objects side by side", cp.min_gap_m, 0.0, 5.0));
  k.push_back(key_real("companion", "max_width_m", "m", "a companion is at most this wide", cp.max_width_m, 0.0, 5.0));
  k.push_back(
      key_real("companion", "max_share", "", "and holds at most this share of the points", cp.max_share, 0.0, 1.0));
  k.push_back(
      key_real("companion", "edge_zone_m", "m", "and lies within this of a lane edge", cp.edge_zone_m, 0.0, 5.0));
  k.push_back(key_real("companion", "max_scan_share", "", "or spans at most this share of the body's scans",
                       cp.max_scan_share, 0.0, 1.0));
  k.push_back(key_real("companion", "max_bottom_m", "m", "and reaches down to this height (a person on the road)",
                       cp.max_bottom_m, 0.0, 1e9));
}

std::vector<ConfigKey> config_keys(AvcdConfig& c) {
  using avc::cloud::RegistrationMode;
  using avc::features::NormalMethod;
  using avc::features::ScalarMode;
  using avc::lms200::Units;
  auto& d = c.driver;
  auto& fe = c.front_end;
  auto& ft = c.features;
  std::vector<ConfigKey> k;
  // [serial]
  k.push_back(
      key_string("serial", "port",
                 "port spec: PATH (libserialport for /dev/tty*, termios otherwise), termios:PATH, libserialport:PATH",
                 c.serial_port));
  k.push_back(key_int_choice("serial", "baud", "bps",
                             "line rate to stream at; the driver finds the device at any rate and switches",
                             d.target_baud, {9600, 19200, 38400, 500000}));
  k.push_back(key_int_choice("serial", "start_baud", "bps",
                             "rate tried first when detecting the device (it powers up at 9600)", d.start_baud,
                             {9600, 19200, 38400, 500000}));
  k.push_back(key_int_choice("serial", "angle_deg", "deg", "scan angle (variant), also the front end's beam layout",
                             d.angle_deg, {100, 180}));
  k.push_back(key_int_choice("serial", "resolution_cdeg", "0.01 deg",
                             "angular resolution (variant); 25 only with angle_deg = 100", d.resolution_cdeg,
                             {100, 50, 25}));
  k.push_back(
      key_named("serial", "units", "range units set on the device", d.units, {{"mm", Units::Mm}, {"cm", Units::Cm}}));
  k.push_back(key_bool(
      "serial", "write_config",
      "allow writing the device's config block (EEPROM) when units or mode differ; false: a mismatch is an error",
      d.write_config));
  k.push_back(
      key_int("serial", "silence_timeout_ms", "ms",
              "no valid telegram for this long while streaming: reinitialise (raised to 4 scan periods at slow rates)",
              d.silence_timeout_ms, 50, 60000));
  k.push_back(key_int("serial", "damage_limit", "telegrams",
                      "abandoned candidates in a row (no valid telegram between) that force a reinitialisation",
                      d.damage_limit, 1, 100000));
  k.push_back(key_int("serial", "backoff_initial_ms", "ms", "first pause before reinitialising; doubled per failure",
                      d.backoff_initial_ms, 10, 600000));
  k.push_back(key_int("serial", "backoff_max_ms", "ms", "cap of the doubling backoff", d.backoff_max_ms, 10, 600000));
  k.push_back(key_int("serial", "stable_after_ms", "ms", "streaming this long resets the backoff", d.stable_after_ms, 0,
                      3600000));
  // [scanner]
  k.push_back(key_real("scanner", "height_m", "m", "optical centre above the road", fe.mount.height_m, 0.5, 20.0));
  k.push_back(
      key_real("scanner", "lateral_m", "m", "optical centre's y in the lane frame", fe.mount.lateral_m, -20.0, 20.0));
  k.push_back(key_real("scanner", "roll_deg", "deg",
                       "mount rotation about +x (along the lane): turns the scan in its plane", fe.mount.roll_deg,
                       -180.0, 180.0));
  k.push_back(key_real("scanner", "pitch_deg", "deg", "mount rotation about +y: tilts the scan plane",
                       fe.mount.pitch_deg, -90.0, 90.0));
  k.push_back(key_real("scanner", "yaw_deg", "deg", "mount rotation about +z (up)", fe.mount.yaw_deg, -180.0, 180.0));
  k.push_back(key_real("scanner", "range_a", "",
                       "range calibration gain a of d = a*L + b (Gomez et al. 2015, sec. 3.1)", fe.range.calibration.a,
                       0.5, 1.5));
  k.push_back(key_real("scanner", "range_b_mm", "mm", "range calibration offset b of d = a*L + b",
                       fe.range.calibration.b_mm, -1000.0, 1000.0));
  k.push_back(key_real("scanner", "min_range_m", "m", "shorter calibrated ranges are invalid", fe.range.min_range_m,
                       0.0, 10.0));
  k.push_back(key_real("scanner", "max_range_m", "m",
                       "distance filter: longer calibrated ranges are invalid (Gomez et al. 2015, sec. 2.2)",
                       fe.range.max_range_m, 0.5, 80.0));
  // [lane]
  k.push_back(key_real("lane", "near_edge_m", "m", "y of the lane's edge on the scanner's side", fe.lane.near_edge_m,
                       0.0, 20.0));
  k.push_back(key_real("lane", "width_m", "m", "lane width; the far edge is near_edge_m + width_m", fe.lane.width_m,
                       1.0, 10.0));
  k.push_back(key_real("lane", "margin_m", "m", "foreground and the cloud crop extend this far beyond both edges",
                       fe.lane.margin_m, 0.0, 5.0));
  k.push_back(
      key_real("lane", "max_height_m", "m", "points higher than this are ignored", fe.lane.max_height_m, 0.5, 20.0));
  k.push_back(key_real("lane", "max_speed_kmh", "km/h",
                       "fastest vehicle expected; at start avcd warns if the link's cross-sections per metre at this "
                       "speed are below the model's training (docs/deploy.md)",
                       c.traffic.max_speed_kmh, 5.0, 200.0));
  // [front_end]
  k.push_back(key_int("front_end", "learn_scans", "scans",
                      "scans at start whose per-beam median is the empty-lane background", fe.background.learn_scans, 1,
                      100000));
  k.push_back(key_real("front_end", "foreground_threshold_m", "m",
                       "a beam is foreground when closer than its background by more than this",
                       fe.background.foreground_threshold_m, 0.01, 5.0));
  k.push_back(key_real("front_end", "background_update_rate", "",
                       "weight of a matching reading in the background's running mean", fe.background.update_rate, 0.0,
                       1.0));
  k.push_back(key_int("front_end", "relearn_scans", "scans",
                      "a beam reading consistently farther this many scans adopts the reading",
                      fe.background.relearn_scans, 1, 1000000));
  k.push_back(key_int("front_end", "absorb_scans", "scans",
                      "a beam foreground this many scans in a row is absorbed (a static object); 0 never",
                      fe.background.absorb_scans, 0, 100000000));
  k.push_back(key_real("front_end", "min_point_height_m", "m",
                       "a foreground beam's point must be this high above the road", fe.segmenter.min_point_height_m,
                       0.0, 5.0));
  k.push_back(key_int("front_end", "min_foreground_beams", "beams", "foreground beams for a scan to count as occupied",
                      fe.segmenter.min_foreground_beams, 1, 401));
  k.push_back(key_int("front_end", "start_scans", "scans", "consecutive occupied scans that start a vehicle",
                      fe.segmenter.start_scans, 1, 10000));
  k.push_back(key_int("front_end", "end_scans", "scans", "consecutive unoccupied scans that end it",
                      fe.segmenter.end_scans, 1, 10000));
  k.push_back(key_int("front_end", "split_clear_scans", "scans",
                      "consecutive clear scans (road seen across the lane) that end it: the tailgating split",
                      fe.segmenter.split_clear_scans, 1, 10000));
  k.push_back(key_real("front_end", "clear_fraction", "",
                       "share of the lane's road beams reading background for a scan to be clear",
                       fe.segmenter.clear_fraction, 0.0, 1.0));
  k.push_back(key_int("front_end", "min_scans", "scans", "vehicles seen in fewer occupied scans are rejected (counted)",
                      fe.segmenter.min_scans, 1, 100000));
  k.push_back(key_int("front_end", "min_points", "points", "vehicles with fewer foreground points are rejected",
                      fe.segmenter.min_points, 0, 10000000));
  k.push_back(key_real("front_end", "min_height_m", "m", "vehicles lower than this are rejected",
                       fe.segmenter.min_height_m, 0.0, 10.0));
  k.push_back(key_real("front_end", "min_length_m", "m", "shorter objects are rejected (pedestrians); 0 off",
                       fe.measure.min_length_m, 0.0, 30.0));
  k.push_back(key_real("front_end", "respeed_min_width_m", "m",
                       "an object shorter than min_length_m but at least this wide had a wrong speed: registered again "
                       "at speed.fallback_mps instead of dropped; 0 off",
                       fe.measure.respeed_min_width_m, 0.0, 10.0));
  k.push_back(key_named("front_end", "registration",
                        "accumulated-mean (x = -v_mean*t, Gomez et al. 2015 sec. 2.1) or integrate-samples",
                        fe.registration.mode,
                        {{"accumulated-mean", RegistrationMode::AccumulatedMean},
                         {"integrate-samples", RegistrationMode::IntegrateSamples}}));
  k.push_back(key_real("front_end", "max_speed_mps", "m/s",
                       "faster mean speeds are unusable (the vehicle is dropped, counted)",
                       fe.registration.max_speed_mps, 1.0, 200.0));
  k.push_back(
      key_int("front_end", "ransac_iterations", "", "RANSAC road-plane hypotheses", fe.road.max_iterations, 1, 10000));
  k.push_back(key_real("front_end", "road_threshold_m", "m",
                       "RANSAC inlier band; points below plane + this are removed as road",
                       fe.road.distance_threshold_m, 0.001, 1.0));
  k.push_back(key_int("front_end", "ransac_seed", "", "RANSAC PRNG seed, reset for every vehicle", fe.road.seed, 0,
                      4294967295ll));
  k.push_back(key_bool("front_end", "remove_static",
                       "drop points whose beam reads its background where that is not road (kerb, barrier, posts "
                       "inside the lane crop; docs/cloud.md \"Static scene\")",
                       fe.road.remove_static));
  k.push_back(key_int("front_end", "max_scans_per_vehicle", "scans",
                      "rows kept per vehicle; a longer one is truncated and flagged", fe.capacity.max_scans_per_vehicle,
                      4, 65535));
  k.push_back(key_int("front_end", "max_points_per_vehicle", "points",
                      "points kept per vehicle cloud; more are dropped and flagged", fe.capacity.max_points_per_vehicle,
                      100, 16777216));
  k.push_back(key_int("front_end", "max_pending_vehicles", "vehicles",
                      "completed vehicles waiting for classification; more are dropped (counted)",
                      fe.capacity.max_pending_vehicles, 1, 64));
  add_hard_case_keys(k, fe);
  // [axles], [trailer] (axle_detector.hpp, trailer_detector.hpp; docs/toll.md "Settings")
  auto& ax = fe.axles;
  k.push_back(key_bool("axles", "enabled", "count axles from the near-side low returns", ax.enabled));
  k.push_back(key_real("axles", "road_band_m", "m", "returns lower than this above the road plane are road",
                       ax.road_band_m, 0.005, 0.5));
  k.push_back(key_real("axles", "contact_max_height_m", "m", "lowest wall return of a wheel on the road: at most this",
                       ax.contact_max_height_m, 0.01, 1.0));
  k.push_back(key_real("axles", "confirm_max_dy_m", "m",
                       "the wall's lowest return needs a beam neighbour this close across (larger: sill-edge mixed "
                       "pixels become axles)",
                       ax.confirm_max_dy_m, 0.005, 0.5));
  k.push_back(key_real("axles", "min_spacing_m", "m", "axles closer than this are one (twin wheels)", ax.min_spacing_m,
                       0.05, 3.0));
  k.push_back(key_real("axles", "merge_gap_m", "m", "wheel runs closer than this are one axle", ax.merge_gap_m, 0.0,
                       2.0));
  k.push_back(key_real("axles", "foot_max_dy_m", "m",
                       "... or a lower return (the tyre face's foot) this close across confirms it (0: off)",
                       ax.foot_max_dy_m, 0.0, 0.5));
  k.push_back(key_real("axles", "bridge_max_gap_m", "m",
                       "one record inside a wheel run whose beam passed under by at most this keeps the run",
                       ax.bridge_max_gap_m, 0.0, 0.5));
  k.push_back(key_real("axles", "min_from_front_m", "m", "a ground contact ending closer to the front is a bumper",
                       ax.min_from_front_m, 0.0, 2.0));
  k.push_back(key_real("axles", "raised_min_dip_m", "m",
                       "a lifted tyre's lowest point is this far below the underside either side of it",
                       ax.raised_min_dip_m, 0.01, 1.0));
  k.push_back(key_real("axles", "raised_max_height_m", "m", "... and at most this high", ax.raised_max_height_m, 0.05,
                       2.0));
  auto& tr = fe.trailer;
  k.push_back(key_bool("trailer", "enabled", "look for a towed trailer or a semitrailer in every vehicle", tr.enabled));
  k.push_back(key_real("trailer", "min_gap_m", "m", "tow-bar gap length along the lane: at least", tr.min_gap_m, 0.0,
                       10.0));
  k.push_back(key_real("trailer", "max_gap_m", "m", "... and at most", tr.max_gap_m, 0.05, 10.0));
  k.push_back(key_int("trailer", "max_bar_points", "points", "a tow-bar scan has at most this many points",
                      tr.max_bar_points, 1, 1000));
  k.push_back(key_int("trailer", "max_stray_rows", "rows",
                      "sparse rows in a row that do not end a tow bar (only beside a thin bar)", tr.max_stray_rows, 0,
                      64));
  k.push_back(key_int("trailer", "thin_bar_points", "points",
                      "a bar is thin when most of its rows have at most this many points", tr.thin_bar_points, 1,
                      1000));
  k.push_back(key_real("trailer", "min_front_m", "m", "the towing vehicle is at least this long", tr.min_front_m, 0.1,
                       30.0));
  k.push_back(key_real("trailer", "min_trailer_m", "m", "a towed trailer is at least this long", tr.min_trailer_m, 0.1,
                       30.0));
  k.push_back(key_bool("trailer", "semitrailers", "also look for a tractor's semitrailer (fifth wheel, no tow bar)",
                       tr.semitrailers));
  k.push_back(key_real("trailer", "semi_cab_min_height_m", "m", "a tractor's cab reaches at least this high",
                       tr.semi_cab_min_height_m, 0.5, 6.0));
  k.push_back(key_real("trailer", "semi_min_trailer_m", "m",
                       "a semitrailer is at least this long (a rigid truck's box behind its cab is shorter)",
                       tr.semi_min_trailer_m, 1.0, 30.0));
  // [features] (recorded in the model: a different value refuses the model)
  k.push_back(key_named("features", "normal_method", "pca-radius (PCL NormalEstimation), pca-organised, integral-image",
                        ft.normals.method,
                        {{"pca-radius", NormalMethod::PcaRadius},
                         {"pca-organised", NormalMethod::PcaOrganised},
                         {"integral-image", NormalMethod::IntegralImage}}));
  k.push_back(
      key_real("features", "normal_radius_m", "m", "normal estimation radius", ft.normals.radius_m, 0.005, 5.0));
  k.push_back(key_real("features", "keypoint_leaf_m", "m", "uniform-sampling voxel of the FPFH keypoints",
                       ft.keypoints.leaf_m, 0.005, 5.0));
  k.push_back(key_real("features", "fpfh_radius_m", "m", "FPFH radius (must exceed normal_radius_m)", ft.fpfh.radius_m,
                       0.005, 10.0));
  k.push_back(key_named("features", "arithmetic", "float (PCL-parity path) or fixed (Q2.29 integer kernels)", ft.scalar,
                        {{"float", ScalarMode::Float}, {"fixed", ScalarMode::FixedQ2_29}}));
  k.push_back(key_int("features", "max_points", "points",
                      "points per vehicle given to the descriptors; more are dropped (counted)", ft.capacity.max_points,
                      100, 16777216));
  k.push_back(key_int("features", "max_keypoints", "points", "FPFH keypoints per vehicle; more are dropped (counted)",
                      ft.capacity.max_keypoints, 1, 1000000));
  // [model]
  k.push_back(key_string("model", "path", "the .avcm model blob (avcd info FILE shows its header)", c.model.path));
  k.push_back(
      key_enum("model", "head",
               "classifier head: default (the model's own), svm, vote (tf-idf voting), vfh (VFH nearest neighbours)",
               c.model.head, {"default", "svm", "vote", "vfh"}));
  k.push_back(key_real_or("model", "min_confidence", "",
                          "reject threshold: a vehicle classified with a lower confidence gets class unknown (GPIO "
                          "code 0) and its best_guess; model (or -1) = the model's own (avcd info shows it; 0 when "
                          "model.head is not the model's default head); 0 = never reject",
                          c.model.min_confidence, 0.0, 1.0, "model"));
  // [camera]
  k.push_back(
      key_bool("camera", "enabled", "false: no camera; every vehicle uses the speed fallback", c.camera.enabled));
  k.push_back(key_string("camera", "device",
                         "camera spec: V4L2 device PATH or v4l2:PATH; replay:FILE.avcf (or file:) is the bench/HIL "
                         "file camera, paced from the serial stream's first scan (docs/camera.md)",
                         c.camera.device));
  k.push_back(key_int("camera", "width_px", "px", "capture width; 0 (with height 0): the device's current size",
                      c.camera.width_px, 0, 4096));
  k.push_back(key_int("camera", "height_px", "px", "capture height", c.camera.height_px, 0, 4096));
  k.push_back(key_enum("camera", "format", "pixel format asked of the device: auto (GREY, else YUYV), grey, yuyv",
                       c.camera.format, {"auto", "grey", "yuyv"}));
  k.push_back(
      key_int("camera", "buffers", "buffers", "V4L2 mmap buffers, mapped once at start", c.camera.buffers, 2, 32));
  k.push_back(key_int_array<4>("camera", "roi_px", "px", "region of interest x, y, w, h; w = h = 0: the whole frame",
                               c.camera.roi_px, 0, 4096));
  k.push_back(
      key_real("camera", "fx_px", "px", "focal length x (pinhole, no distortion)", c.camera.fx_px, 1.0, 100000.0));
  k.push_back(key_real("camera", "fy_px", "px", "focal length y", c.camera.fy_px, 1.0, 100000.0));
  k.push_back(key_real("camera", "cx_px", "px", "principal point x", c.camera.cx_px, 0.0, 4096.0));
  k.push_back(key_real("camera", "cy_px", "px", "principal point y", c.camera.cy_px, 0.0, 4096.0));
  k.push_back(key_double_array<3>("camera", "position_m", "m", "camera centre x, y, z in the lane frame",
                                  c.camera.position_m, -100.0, 100.0));
  k.push_back(key_real("camera", "yaw_deg", "deg", "camera yaw about +z (0: looks along -y, back across the lane)",
                       c.camera.yaw_deg, -180.0, 180.0));
  k.push_back(key_real("camera", "pitch_deg", "deg", "camera pitch, positive tilts the optical axis down",
                       c.camera.pitch_deg, -90.0, 90.0));
  k.push_back(
      key_real("camera", "roll_deg", "deg", "camera roll about the optical axis", c.camera.roll_deg, -180.0, 180.0));
  k.push_back(key_real("camera", "plane_y_m", "m", "y of the vehicles' side plane the features lie on",
                       c.camera.plane_y_m, -100.0, 100.0));
  k.push_back(key_int("camera", "fault_timeout_ms", "ms", "no frame for this long is a camera fault (speed fallback)",
                      c.camera.fault_timeout_ms, 50, 600000));
  auto& vi = c.vision;
  k.push_back(key_real("camera", "dark_luma", "0..255",
                       "ROI mean luma below this is a dark frame (no measurement; the speed falls back)", vi.dark_luma,
                       0.0, 255.0));
  k.push_back(key_int("camera", "warmup_frames", "frames", "frames that only train the background model",
                      vi.warmup_frames, 0, 100000));
  k.push_back(key_int("camera", "mog2_history", "frames", "MOG2 background history (OpenCV's default 500)",
                      vi.mog2_history, 1, 100000));
  k.push_back(key_real("camera", "mog2_var_threshold", "", "MOG2 squared Mahalanobis threshold (OpenCV's default 16)",
                       vi.mog2_var_threshold, 0.1, 1000.0));
  k.push_back(key_int("camera", "min_blob_area_px", "px", "smaller foreground blobs are ignored", vi.min_blob_area_px,
                      1, 10000000));
  k.push_back(key_int("camera", "max_features", "features", "KLT features per track", vi.max_features, 5, 10000));
  k.push_back(key_bool("camera", "lane_band",
                       "background model only on the image rows that see the lane's space ([lane] edges, margin_m, "
                       "max_height_m); off: every row (docs/camera.md)",
                       vi.lane_band));
  k.push_back(
      key_int("camera", "lk_window_px", "px", "pyramidal Lucas-Kanade window side (odd)", vi.lk_window_px, 3, 101));
  k.push_back(key_int("camera", "lk_max_level", "levels", "pyramid levels above the base", vi.lk_max_level, 0, 8));
  k.push_back(key_int("camera", "min_measurements", "frames", "measured frames a track needs to be a valid speed",
                      vi.min_measurements, 1, 10000));
  k.push_back(key_int("camera", "opencv_threads", "threads", "OpenCV worker threads (1: all on the camera thread)",
                      vi.opencv_threads, -1, 64));
  // [speed]
  k.push_back(key_named("speed", "fallback",
                        "speed when no camera track matches: last (last good camera estimate, then fallback_mps) or "
                        "config (fallback_mps)",
                        c.speed.fallback_last_good, {{"last", true}, {"config", false}}));
  k.push_back(key_real("speed", "fallback_mps", "m/s", "the configured fallback speed", c.speed.configured_speed_mps,
                       0.1, 100.0));
  k.push_back(key_real("speed", "last_max_age_s", "s", "a last good estimate older than this is not used",
                       c.speed.last_good_max_age_s, 0.0, 86400.0));
  k.push_back(key_real("speed", "min_mps", "m/s",
                       "camera track means below this are not a pass; slower registrations are unusable",
                       c.speed.min_speed_mps, 0.0, 100.0));
  k.push_back(key_real("speed", "match_slack_s", "s",
                       "allowed gap between a camera track's predicted pass and the laser's", c.speed.match_slack_s,
                       0.0, 60.0));
  k.push_back(
      key_bool("speed", "rescale_with_laser",
               "rescale the camera's speed from camera.plane_y_m to the vehicle's far side as the laser measured it",
               c.speed.rescale_with_laser));
  k.push_back(key_real("speed", "clear_view_s", "s",
                       "wait at most this long after a pass for the camera (a pass whose window already holds enough "
                       "measurements is answered at once)",
                       c.speed.clear_view_s, 0.0, 60.0));
  k.push_back(key_int("speed", "max_tracks", "tracks", "finished camera tracks kept for matching", c.speed.max_tracks,
                      1, 4096));
  // [gpio]
  k.push_back(key_enum("gpio", "backend", "gpiod (libgpiod), fake (records line changes; tests, replay) or none",
                       c.gpio.backend, {"gpiod", "fake", "none"}));
  k.push_back(key_string("gpio", "chip", "GPIO chip: name, path, label or number", c.gpio.chip));
  k.push_back(
      key_int_list("gpio", "class_lines", "line offsets",
                   "class code lines, least significant bit first; code = class id + 1 (bike 1 .. suv 9), 0 = unknown",
                   c.gpio.class_lines, 4, 8, 0, 511));
  k.push_back(
      key_enum("gpio", "code",
               "class code on the lines: body (class id + 1, 0 unknown) or toll (the toll class's code in toll.table)",
               c.gpio.code, {"body", "toll"}));
  k.push_back(key_optional_path(
      "toll", "table",
      "toll scheme table (docs/toll.md; shipped: /usr/share/avcd/toll/tls8+1.csv, invias.csv); empty: no toll classes",
      c.toll.table));
  k.push_back(key_int("gpio", "strobe_line", "line offset", "pulsed once the class code is valid",
                      c.gpio.hw.strobe_line, -1, 511));
  k.push_back(key_int("gpio", "present_line", "line offset", "active while a vehicle is in the scan plane; -1 unused",
                      c.gpio.hw.vehicle_present_line, -1, 511));
  k.push_back(key_int("gpio", "fault_line", "line offset",
                      "active while a fault is active (serial link down, event log failing); -1 unused",
                      c.gpio.hw.fault_line, -1, 511));
  k.push_back(key_int("gpio", "heartbeat_line", "line offset",
                      "toggles every heartbeat_ms / 2 while processing runs; -1 unused", c.gpio.hw.heartbeat_line, -1,
                      511));
  k.push_back(key_int("gpio", "strobe_ms", "ms", "strobe pulse width", c.gpio.hw.strobe_width_ms, 1, 10000));
  k.push_back(
      key_int("gpio", "heartbeat_ms", "ms", "full heartbeat period; 0 off", c.gpio.hw.heartbeat_period_ms, 0, 3600000));
  k.push_back(key_bool("gpio", "active_low", "invert every output line at the pin", c.gpio.hw.active_low));
  k.push_back(key_bool("gpio", "fault_on_camera", "also raise the fault line while the camera is lost",
                       c.gpio.fault_on_camera));
  // [events]
  k.push_back(key_string("events", "path", "JSON Lines event log, appended and synced per event", c.events.path));
  k.push_back(key_bytes("events", "rotate_bytes",
                        "rotate (path -> path.1 -> ...) before the log would exceed this; K, M, G suffixes",
                        c.events.rotate_bytes, 1, 1ull << 40));
  k.push_back(key_int("events", "keep", "files", "rotated files kept (path.1 .. path.keep); 0 keeps none",
                      c.events.keep, 0, 1000));
  k.push_back(
      key_bool("events", "echo_stdout", "also print each event on stdout once it is synced", c.events.echo_stdout));
  // [status]
  k.push_back(key_real("status", "interval_s", "s", "status line period on stderr; 0 disables it", c.status.interval_s,
                       0.0, 86400.0));
  // [queues]
  k.push_back(key_int("queues", "scans", "scans",
                      "serial reader -> processing queue capacity (drop-newest when full, counted)", c.queues.scans, 4,
                      65536));
  k.push_back(
      key_int("queues", "camera", "messages",
              "camera -> processing queue capacity: frame times and finished tracks (drop-newest when full, counted)",
              c.queues.camera, 8, 65536));
  // [record]
  auto& rc = c.record;
  k.push_back(key_optional_path("record", "dir",
                                "keep the raw serial stream (and frames) in rotating session directories DIR/<UTC "
                                "start>/, replayable with avcd replay; empty: off",
                                rc.dir));
  k.push_back(key_real("record", "segment_s", "s",
                       "length of one session directory (a rotation waits for a clear lane, at most 60 s more)",
                       rc.segment_s, 1.0, 86400.0));
  k.push_back(key_bytes("record", "max_bytes",
                        "disk bound over all kept sessions in dir; the oldest are deleted first, never the one being "
                        "written; K, M, G suffixes",
                        rc.max_bytes, 1ull << 20, 1ull << 50));
  k.push_back(key_bool(
      "record", "frames",
      "also keep the camera frames from frame_pad_s before to frame_pad_s after each pass (laser: vehicle present)",
      rc.frames));
  k.push_back(
      key_real("record", "frame_pad_s", "s", "frames kept before and after each pass", rc.frame_pad_s, 0.0, 10.0));
  k.push_back(key_int(
      "record", "serial_buffers", "buffers",
      "4 KiB serial read buffers queued for the writer thread (allocated at start); a full queue drops and counts",
      rc.serial_buffers, 8, 65536));
  k.push_back(key_int(
      "record", "frame_buffers", "frames",
      "frame buffers for the writer (width*height bytes each, at start); should cover (frame_pad_s + 0.5 s) of frames",
      rc.frame_buffers, 4, 4096));
  k.push_back(key_real("record", "retry_s", "s",
                       "after a write error (disk full, unwritable dir) recording pauses this long, then retries",
                       rc.retry_s, 0.1, 86400.0));
  // [uplink] (docs/fleet.md)
  auto& up = c.uplink;
  k.push_back(key_bool("uplink", "enabled",
                       "publish every logged event to an MQTT broker (store-and-forward from the event log)",
                       up.enabled));
  k.push_back(key_optional_path("uplink", "url", "broker: mqtt://host:port or mqtts://host:port (TLS)", up.url));
  k.push_back(key_optional_path("uplink", "site", "site name, a topic level: avc/<site>/<lane>/events", up.site));
  k.push_back(key_optional_path("uplink", "lane", "lane name, a topic level", up.lane));
  k.push_back(key_optional_path("uplink", "client_id", "MQTT client id; empty: avcd-<site>-<lane>", up.client_id));
  k.push_back(key_int_choice(
      "uplink", "qos", "",
      "QoS of the events: 1 (at least once; the offset advances on PUBACK), 2, or 0 (at most once: advances when sent)",
      up.qos, {0, 1, 2}));
  k.push_back(key_optional_path(
      "uplink", "ca_file", "mqtts: CA certificates (PEM) the broker's certificate must chain to; empty: /etc/ssl/certs",
      up.ca_file));
  k.push_back(key_optional_path("uplink", "cert_file", "mqtts: client certificate (PEM), with key_file", up.cert_file));
  k.push_back(key_optional_path("uplink", "key_file", "mqtts: client private key (PEM)", up.key_file));
  k.push_back(key_optional_path("uplink", "username", "MQTT username; empty: none", up.username));
  k.push_back(key_optional_path("uplink", "password_file",
                                "file whose first line is the MQTT password (keep it mode 0600)", up.password_file));
  k.push_back(
      key_int("uplink", "keepalive_s", "s", "MQTT keepalive; also the connect timeout", up.keepalive_s, 5, 3600));
  k.push_back(key_optional_path(
      "uplink", "offset_file", "the last seq the broker acknowledged (written with fsync); the uplink resumes after it",
      up.offset_file));
  k.push_back(key_real("uplink", "status_interval_s", "s", "period of the retained avc/<site>/<lane>/status message",
                       up.status_interval_s, 1.0, 86400.0));
  return k;
}

bool parse_config_text(std::string_view text, const std::string& source, AvcdConfig* cfg,
                       std::vector<ConfigError>* errors) {
  const std::size_t errors_before = errors->size();
  std::vector<ConfigKey> keys = config_keys(*cfg);
  std::map<std::string, ConfigKey*> by_name;
  for (auto& k : keys) by_name[k.full_name()] = &k;
  std::set<std::string> sections(std::begin(kSections), std::end(kSections));

  LineMap lines;
  std::string section;
  bool section_ok = false;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    // Comments: a line starting with # or ;, or " #" / "\t#" after a value.
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#' || t.front() == ';') {
      if (eol == text.size()) break;
      continue;
    }
    for (std::size_t i = 1; i < t.size(); ++i)
      if ((t[i] == '#' || t[i] == ';') && (t[i - 1] == ' ' || t[i - 1] == '\t')) {
        t = trim(t.substr(0, i));
        break;
      }
    if (t.front() == '[') {
      if (t.back() != ']') {
        errors->push_back({source, line_no, "", std::string(t), "section header without ']'"});
        section_ok = false;
      } else {
        section = std::string(trim(t.substr(1, t.size() - 2)));
        section_ok = sections.count(section) != 0;
        if (!section_ok) {
          std::string list;
          for (const char* s : kSections) list += (list.empty() ? "" : ", ") + std::string(s);
          errors->push_back({source, line_no, "", "[" + section + "]", "unknown section (known: " + list + ")"});
        }
      }
    } else {
      const std::size_t eq = t.find('=');
      if (eq == std::string_view::npos) {
        errors->push_back({source, line_no, "", std::string(t), "expected 'key = value'"});
      } else if (section.empty()) {
        errors->push_back({source, line_no, std::string(trim(t.substr(0, eq))), std::string(trim(t.substr(eq + 1))),
                           "key outside any [section]"});
      } else if (section_ok) {
        const std::string name = std::string(trim(t.substr(0, eq)));
        const std::string value = std::string(trim(t.substr(eq + 1)));
        const std::string full = section + "." + name;
        const auto it = by_name.find(full);
        if (it == by_name.end()) {
          std::string hint;
          for (const auto& k : keys)
            if (k.section == section && edit_distance(k.name, name) <= 2)
              hint = " (did you mean " + k.full_name() + "?)";
          errors->push_back({source, line_no, full, value, "unknown key" + hint});
        } else if (lines.count(full) != 0) {
          errors->push_back(
              {source, line_no, full, value, "set twice (first on line " + std::to_string(lines[full]) + ")"});
        } else {
          lines[full] = line_no;
          const std::string why = it->second->set(value);
          if (!why.empty()) errors->push_back({source, line_no, full, value, why});
        }
      }
    }
    if (eol == text.size()) break;
  }
  finalize_config(cfg);
  validate_impl(*cfg, source, lines, errors);
  return errors->size() == errors_before;
}

bool load_config_file(const std::string& path, AvcdConfig* cfg, std::vector<ConfigError>* errors) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    errors->push_back({path, 0, "", "", "cannot open the config file"});
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    errors->push_back({path, 0, "", "", "cannot read the config file"});
    return false;
  }
  return parse_config_text(ss.str(), path, cfg, errors);
}

void validate_config(const AvcdConfig& cfg, std::vector<ConfigError>* errors) {
  validate_impl(cfg, "<config>", {}, errors);
}

void print_config_markdown(std::FILE* out) {
  AvcdConfig defaults;
  const auto keys = config_keys(defaults);
  std::string section;
  for (const auto& k : keys) {
    if (k.section != section) {
      section = k.section;
      std::fprintf(out, "\n### [%s]\n\n| key | default | unit | meaning |\n|---|---|---|---|\n", section.c_str());
    }
    std::fprintf(out, "| `%s` | `%s` | %s | %s |\n", k.full_name().c_str(), k.get().c_str(), k.unit.c_str(),
                 k.doc.c_str());
  }
}

void print_config(const AvcdConfig& cfg, std::FILE* out) {
  AvcdConfig copy = cfg;
  AvcdConfig defaults;
  const auto keys = config_keys(copy);
  const auto default_keys = config_keys(defaults);
  std::string section;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto& k = keys[i];
    if (k.section != section) {
      section = k.section;
      std::fprintf(out, "%s[%s]\n", i == 0 ? "" : "\n", section.c_str());
    }
    std::string note = k.unit.empty() ? "" : k.unit + "; ";
    note += "default " + default_keys[i].get();
    std::fprintf(out, "# %s (%s)\n%s = %s\n", k.doc.c_str(), note.c_str(), k.name.c_str(), k.get().c_str());
  }
}

}  // namespace avcd
