#include "avc/pipeline/event.hpp"

#include <charconv>
#include <cmath>

namespace avc::pipeline {
namespace {

/// Appends to a span, remembering overflow (sticky) instead of writing past the end.
class Writer {
 public:
  explicit Writer(std::span<char> out) : out_(out) {}

  void raw(std::string_view s) {
    if (failed_ || s.size() > out_.size() - n_) {
      failed_ = true;
      return;
    }
    for (char c : s) out_[n_++] = c;
  }
  void ch(char c) {
    if (failed_ || n_ == out_.size()) {
      failed_ = true;
      return;
    }
    out_[n_++] = c;
  }
  /// A JSON string with the escapes RFC 8259 section 7 requires.
  void string(std::string_view s) {
    static constexpr char kHex[] = "0123456789abcdef";
    ch('"');
    for (char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        ch('\\');
        ch(c);
      } else if (u < 0x20) {
        raw("\\u00");
        ch(kHex[u >> 4]);
        ch(kHex[u & 0xF]);
      } else {
        ch(c);
      }
    }
    ch('"');
  }
  void uinteger(std::uint64_t v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    raw({buf, static_cast<std::size_t>(r.ptr - buf)});
  }
  /// Fixed notation with `decimals` digits; null for NaN or infinity (JSON has neither).
  void number(double v, int decimals) {
    if (!std::isfinite(v)) {
      raw("null");
      return;
    }
    if (v == 0.0) v = 0.0;  // no "-0.000"
    char buf[48];
    // Fixed notation below 1e15; beyond it scientific (still JSON, and short).
    auto r = std::fabs(v) < 1e15 ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals)
                                 : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, 6);
    if (r.ec != std::errc{}) {
      failed_ = true;
      return;
    }
    std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
    // -0.0000 after rounding a tiny negative: print it without the sign.
    bool all_zero = true;
    for (char c : s)
      if (c >= '1' && c <= '9') all_zero = false;
    if (all_zero && !s.empty() && s[0] == '-') s.remove_prefix(1);
    raw(s);
  }
  void key(std::string_view k) {
    if (n_ > 1) ch(',');
    string(k);
    ch(':');
  }

  bool failed() const { return failed_; }
  std::size_t size() const { return n_; }

 private:
  std::span<char> out_;
  std::size_t n_ = 0;
  bool failed_ = false;
};

void write_axles(Writer& w, const Event& e) {
  w.key("axles");
  w.uinteger(e.axles);
  w.key("axle_positions_m");
  w.ch('[');
  const std::size_t n = e.axles < kMaxEventAxles ? e.axles : kMaxEventAxles;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) w.ch(',');
    w.number(e.axle_positions_m[i], 3);
  }
  w.ch(']');
  w.key("raised_axles");
  w.uinteger(e.raised_axles);
  w.key("height_over_first_axle_m");
  w.number(e.height_over_first_axle_m, 3);
  w.key("trailer");
  w.raw(e.trailer ? "true" : "false");
  w.key("trailer_kind");
  w.raw(!e.trailer ? "null" : e.semitrailer ? "\"semitrailer\"" : "\"towed\"");
  w.key("trailer_length_m");
  w.number(e.trailer_length_m, 3);
  w.key("trailer_axles");
  w.uinteger(e.trailer_axles);
  if (e.reversed) {  // issue 12 §3: only when true, so that other events keep their bytes
    w.key("reversed");
    w.raw("true");
  }
  w.key("toll_class");
  if (e.toll_scheme.length == 0)
    w.raw("null");
  else
    w.string(e.toll_class.view());
  w.key("toll_scheme");
  if (e.toll_scheme.length == 0)
    w.raw("null");
  else
    w.string(e.toll_scheme.view());
}

}  // namespace

const char* event_class_name(int class_id) {
  return class_id >= 0 && class_id < kNumClasses ? kClassNames[class_id] : "unknown";
}

std::size_t format_event_json(const Event& e, std::span<char> out) {
  // The serialised size is bounded (fixed strings, fixed decimals, fixed notation only below
  // 1e15), well below kMaxEventJsonBytes; the Writer still refuses to overflow `out`.
  Writer w(out);
  w.ch('{');
  w.key("id");
  w.uinteger(e.id);
  w.key("class");
  w.string(event_class_name(e.class_id));
  w.key("best_guess");
  w.string(event_class_name(e.best_guess_id));
  w.key("confidence");
  w.number(e.confidence, 4);
  w.key("scores");
  w.ch('{');
  for (int c = 0; c < kNumClasses; ++c) {
    if (c > 0) w.ch(',');
    w.string(kClassNames[c]);
    w.ch(':');
    w.number(e.scores[static_cast<std::size_t>(c)], 4);
  }
  w.ch('}');
  w.key("head");
  w.string(e.head.view());
  w.key("model_id");
  w.string(e.model_id.view());
  w.key("speed_mps");
  w.number(e.speed_mps, 3);
  w.key("speed_source");
  w.string(e.speed_source.view());
  w.key("speed_quality");  // a nested object: its keys are written without key()'s comma rule
  w.ch('{');
  w.string("samples");
  w.ch(':');
  w.uinteger(e.speed_samples);
  w.ch(',');
  w.string("spread_mps");
  w.ch(':');
  w.number(e.speed_spread_mps, 3);
  w.ch(',');
  w.string("coverage");
  w.ch(':');
  w.number(e.speed_coverage, 3);
  w.ch(',');
  w.string("doubtful");
  w.ch(':');
  w.raw(e.speed_doubtful ? "true" : "false");
  w.ch('}');
  w.key("length_m");
  w.number(e.length_m, 3);
  w.key("width_m");
  w.number(e.width_m, 3);
  w.key("height_m");
  w.number(e.height_m, 3);
  w.key("t_start_s");
  w.number(e.t_start_s, 6);
  w.key("t_end_s");
  w.number(e.t_end_s, 6);
  w.key("latency_ms");
  w.number(e.latency_ms, 3);
  w.key("compute_ms");
  w.number(e.compute_ms, 3);
  w.key("scans");
  w.uinteger(e.n_scans);
  w.key("points");
  w.uinteger(e.n_points);
  w.key("truncated");
  w.raw(e.truncated ? "true" : "false");
  write_axles(w, e);
  w.key("seq");  // the fleet's key (docs/fleet.md), after the vehicle's
  w.uinteger(e.seq);
  w.ch('}');
  w.ch('\n');
  return w.failed() ? 0 : w.size();
}

}  // namespace avc::pipeline
