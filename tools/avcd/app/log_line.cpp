#include "log_line.hpp"

#include <cstdarg>
#include <cstdio>

namespace avcd {
namespace {

void vlog(const char* tag, const char* fmt, va_list ap) {
  char buf[1024];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  if (tag != nullptr && tag[0] != '\0')
    std::fprintf(stderr, "avcd: %s: %s\n", tag, buf);
  else
    std::fprintf(stderr, "avcd: %s\n", buf);
}

}  // namespace

void log_tagged(const char* tag, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(tag, fmt, ap);
  va_end(ap);
}

namespace rt {
void log_line(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(nullptr, fmt, ap);
  va_end(ap);
}
}  // namespace rt

}  // namespace avcd
