#include "aligned_alloc_counter.hpp"

#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define AVC_CAM_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AVC_CAM_UNDER_ASAN 1
#endif
#endif

namespace {
thread_local std::uint64_t t_aligned = 0;
}

#if !defined(AVC_CAM_UNDER_ASAN)
extern "C" {
void* __libc_memalign(std::size_t alignment, std::size_t size);
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  ++t_aligned;
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++t_aligned;
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  ++t_aligned;
  return __libc_memalign(alignment, size);
}
}
#endif

namespace avc::test {
std::uint64_t aligned_count() { return t_aligned; }
bool counts_aligned() {
#if defined(AVC_CAM_UNDER_ASAN)
  return false;
#else
  return true;
#endif
}
}  // namespace avc::test
