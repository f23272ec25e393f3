#include "avc/pipeline/toll_scheme.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace avc::pipeline {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Splits `line` at commas into at most N fields. @return the field count (N + 1: too many).
template <std::size_t N>
std::size_t split(std::string_view line, std::array<std::string_view, N>* f) {
  std::size_t n = 0;
  while (true) {
    const std::size_t c = line.find(',');
    if (n == N) return N + 1;
    (*f)[n++] = trim(line.substr(0, c));
    if (c == std::string_view::npos) return n;
    line.remove_prefix(c + 1);
  }
}

bool parse_float(std::string_view s, float* v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && std::isfinite(*v);
}

/// N, LO-HI, LO+ or '*' (floats; axles are checked to be whole by the caller).
bool parse_range(std::string_view s, float* lo, float* hi) {
  if (s == "*") return true;
  if (!s.empty() && s.back() == '+') return parse_float(s.substr(0, s.size() - 1), lo);
  const std::size_t d = s.find('-', 1);
  if (d == std::string_view::npos) {
    if (!parse_float(s, lo)) return false;
    *hi = *lo;
    return true;
  }
  return parse_float(s.substr(0, d), lo) && parse_float(s.substr(d + 1), hi) && *lo <= *hi;
}

int find_class(const TollScheme& s, std::string_view name) {
  for (std::size_t i = 0; i < s.n_classes; ++i)
    if (s.classes[i].name.view() == name) return static_cast<int>(i);
  return -1;
}

bool parse_bodies(std::string_view s, std::uint16_t* mask) {
  if (s == "*") {
    *mask = 0xFFFF;
    return true;
  }
  *mask = 0;
  while (!s.empty()) {
    const std::size_t bar = s.find('|');
    const std::string_view name = trim(s.substr(0, bar));
    int id = -1;
    for (int c = 0; c < kNumClasses; ++c)
      if (name == kClassNames[c]) id = c;
    if (name == "unknown") id = kNumClasses;
    if (id < 0) return false;
    *mask = static_cast<std::uint16_t>(*mask | (1u << id));
    if (bar == std::string_view::npos) break;
    s.remove_prefix(bar + 1);
  }
  return *mask != 0;
}

/// One rule line's fields (after "rule"). @return nullptr or the cause.
const char* parse_rule(const TollScheme& s, const std::array<std::string_view, 7>& f, TollRule* r) {
  const int cls = find_class(s, f[1]);
  if (cls < 0) return "rule names a class not declared by an earlier 'class' line";
  r->toll_class = static_cast<std::uint8_t>(cls);
  if (!parse_bodies(f[2], &r->bodies))
    return "bodies must be '*' or body classes joined by '|' (bike bus truck jeep van hatchback pickup sedan suv "
           "unknown)";
  float lo = 0.f, hi = 65535.f;
  if (!parse_range(f[3], &lo, &hi) || lo < 0.f || hi > 65535.f || lo != std::floor(lo) || (hi != std::floor(hi)))
    return "axles must be N, LO-HI, LO+ (whole numbers) or '*'";
  r->axles_lo = static_cast<std::uint16_t>(lo);
  r->axles_hi = static_cast<std::uint16_t>(hi);
  if (f[4] == "yes")
    r->trailer = 1;
  else if (f[4] == "no")
    r->trailer = 0;
  else if (f[4] == "semi")
    r->trailer = 2;
  else if (f[4] == "towed")
    r->trailer = 3;
  else if (f[4] == "*")
    r->trailer = -1;
  else
    return "trailer must be yes, no, semi, towed or '*'";
  if (!parse_range(f[5], &r->hofa_lo_m, &r->hofa_hi_m))
    return "height over the first axle must be H, LO-HI, LO+ (metres) or '*'";
  return nullptr;
}

/// One line. @return nullptr or the cause.
const char* parse_line(std::string_view line, TollScheme* s) {
  std::array<std::string_view, 7> f{};
  const std::size_t n = split(line, &f);
  if (f[0] == "scheme") {
    if (n != 2 || f[1].empty() || f[1].size() > 23) return "expected 'scheme,NAME' (1-23 characters)";
    s->name = f[1];
  } else if (f[0] == "class") {
    unsigned code = 0;
    const auto r = std::from_chars(f[2].data(), f[2].data() + f[2].size(), code);
    if (n != 3 || f[1].empty() || f[1].size() > 15) return "expected 'class,NAME,CODE' (NAME 1-15 characters)";
    if (r.ec != std::errc{} || r.ptr != f[2].data() + f[2].size() || code < 1 || code > 255)
      return "class code must be a whole number 1..255";
    if (find_class(*s, f[1]) >= 0) return "class declared twice";
    if (s->n_classes == kMaxTollClasses) return "more than 16 classes";
    s->classes[s->n_classes++] = {f[1], static_cast<std::uint8_t>(code)};
  } else if (f[0] == "rule") {
    if (n != 6) return "expected 'rule,CLASS,BODIES,AXLES,TRAILER,HOFA' (6 fields)";
    if (s->n_rules == kMaxTollRules) return "more than 64 rules";
    TollRule r;
    if (const char* why = parse_rule(*s, f, &r)) return why;
    s->rules[s->n_rules++] = r;
  } else if (f[0] == "unclassifiable") {
    if (n != 2) return "expected 'unclassifiable,CLASS'";
    const int c = find_class(*s, f[1]);
    if (c < 0) return "unclassifiable names a class not declared by an earlier 'class' line";
    s->unclassifiable = c;
  } else {
    return "unknown line kind (scheme, class, rule, unclassifiable)";
  }
  return nullptr;
}

}  // namespace

Status parse_toll_scheme(std::string_view text, TollScheme* out, std::span<char> error) {
  *out = TollScheme{};
  std::size_t line_no = 0;
  const auto fail = [&](const char* why) {
    if (!error.empty()) std::snprintf(error.data(), error.size(), "line %zu: %s", line_no, why);
    out->unclassifiable = -1;
    return Status::InvalidArgument;
  };
  while (!text.empty()) {
    ++line_no;
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    if (const char* why = parse_line(line, out)) return fail(why);
  }
  if (out->name.length == 0) return fail("no 'scheme,NAME' line");
  if (out->unclassifiable < 0) return fail("no 'unclassifiable,CLASS' line");
  if (out->n_rules == 0) return fail("no rule");
  return Status::Ok;
}

int toll_class_of(const TollScheme& s, int body_class_id, unsigned axles, TrailerKind trailer, float hofa_m) {
  const std::int8_t kind = trailer == TrailerKind::Semi ? 2 : trailer == TrailerKind::Towed ? 3 : 0;
  const unsigned body = body_class_id >= 0 && body_class_id < kNumClasses ? static_cast<unsigned>(body_class_id)
                                                                          : static_cast<unsigned>(kNumClasses);
  for (std::size_t i = 0; i < s.n_rules; ++i) {
    const TollRule& r = s.rules[i];
    if (!(r.bodies & (1u << body))) continue;
    if (axles < r.axles_lo || axles > r.axles_hi) continue;
    if (r.trailer >= 0 && !(r.trailer == kind || (r.trailer == 1 && kind != 0))) continue;
    const bool any_height = r.hofa_lo_m <= -1e29f && r.hofa_hi_m >= 1e29f;
    if (!any_height && !(hofa_m >= r.hofa_lo_m && hofa_m <= r.hofa_hi_m)) continue;
    return r.toll_class;
  }
  return s.unclassifiable;
}

std::uint8_t apply_toll_scheme(const TollScheme& s, Event* e) {
  if (!s.loaded()) return 0;
  const TrailerKind kind = !e->trailer ? TrailerKind::None : e->semitrailer ? TrailerKind::Semi : TrailerKind::Towed;
  const int c = toll_class_of(s, e->class_id, e->axles, kind, e->height_over_first_axle_m);
  e->toll_scheme = s.name.view();
  e->toll_class = s.classes[static_cast<std::size_t>(c)].name.view();
  return s.classes[static_cast<std::size_t>(c)].code;
}

}  // namespace avc::pipeline
