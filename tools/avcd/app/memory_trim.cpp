// release_startup_file_pages(): /proc/self/smaps, MADV_DONTNEED on clean read-only file mappings.
#include "memory_trim.hpp"

#include <sys/mman.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace avcd {
namespace {

struct Vma {
  unsigned long lo = 0, hi = 0;
  bool candidate = false;  ///< file-backed, not writable
  long rss_kb = -1, anon_kb = -1;
};

void release(const Vma& v, FilePageRelease* out) {
  if (!v.candidate || v.rss_kb <= 0 || v.anon_kb != 0) return;
  if (::madvise(reinterpret_cast<void*>(v.lo), v.hi - v.lo, MADV_DONTNEED) != 0) return;
  ++out->mappings;
  out->bytes += static_cast<std::size_t>(v.rss_kb) * 1024;
}

}  // namespace

FilePageRelease release_startup_file_pages() {
  FilePageRelease out;
  std::FILE* f = std::fopen("/proc/self/smaps", "r");
  if (!f) return out;
  out.ok = true;
  char line[512];
  Vma v;
  while (std::fgets(line, sizeof line, f)) {
    unsigned long lo = 0, hi = 0;
    char perms[8] = {};
    char path[256] = {};
    long kb = 0;
    if (std::sscanf(line, "%lx-%lx %7s %*s %*s %*s %255s", &lo, &hi, perms, path) >= 3 && std::strchr(line, '-') &&
        line[0] != ' ' && std::strlen(perms) == 4) {
      release(v, &out);  // the previous mapping, now that all of its fields are read
      v = Vma{};
      v.lo = lo;
      v.hi = hi;
      v.candidate = path[0] == '/' && perms[1] != 'w' && perms[3] == 'p';
    } else if (std::sscanf(line, "Rss: %ld kB", &kb) == 1) {
      v.rss_kb = kb;
    } else if (std::sscanf(line, "Anonymous: %ld kB", &kb) == 1) {
      v.anon_kb = kb;
    }
  }
  release(v, &out);
  std::fclose(f);
  return out;
}

}  // namespace avcd
