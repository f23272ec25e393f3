// Counts posix_memalign / memalign / aligned_alloc calls on this thread. OpenCV's cv::fastMalloc
// (every cv::Mat buffer) allocates through posix_memalign, which tests/support/alloc_counter.cpp
// does not wrap outside ASan (under ASan its malloc hook sees every allocation already, so these
// wrappers are not compiled and aligned_count() stays 0).
#pragma once
#include <cstdint>

namespace avc::test {
std::uint64_t aligned_count();
/// True when the wrappers are active (non-ASan builds).
bool counts_aligned();

}  // namespace avc::test
