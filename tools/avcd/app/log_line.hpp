// avcd's one logger (stderr): "avcd: " [tag ": "] message, one line per call. Shared by the
// runtime (rt::log_line) and the uplink thread (tag "uplink"); in avcd_app_base, which both
// link. One fprintf per line, so lines of different threads do not interleave.
#pragma once

namespace avcd {

/// "avcd: <tag>: <message>" (tag null or empty: "avcd: <message>"); cut at ~1 KiB.
void log_tagged(const char* tag, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

namespace rt {
/// One line on stderr, "avcd: " first.
void log_line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
}  // namespace rt

}  // namespace avcd
