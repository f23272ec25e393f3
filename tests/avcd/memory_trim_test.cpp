// release_startup_file_pages() (tools/avcd/app/memory_trim.hpp): it gives back the resident
// pages of clean read-only file mappings, and never touches a mapping with a written page.
#include "memory_trim.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;

/// Resident KiB of this process (/proc/self/statm).
long rss_kib() {
  long pages = 0, resident = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return -1;
  if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = -1;
  std::fclose(f);
  return resident * (::sysconf(_SC_PAGESIZE) / 1024);
}

TEST(MemoryTrim, ReleasesCleanReadOnlyFileMappingsAndKeepsWrittenPages) {
  const fs::path path = fs::path(::testing::TempDir()) / ("avcd_trim_" + std::to_string(::getpid()));
  const std::size_t n = 8u << 20;  // 8 MiB of a known pattern
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::string block(1 << 16, '\0');
    for (std::size_t i = 0; i < block.size(); ++i) block[i] = static_cast<char>(i * 7 + 3);
    for (std::size_t i = 0; i < n / block.size(); ++i) ASSERT_EQ(std::fwrite(block.data(), 1, block.size(), f), block.size());
    std::fclose(f);
  }
  const int fd = ::open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  // A: read-only, read in full (resident, clean). B: private, one byte written, then made
  // read-only (a relocated library's RELRO segment looks like this): it must be kept.
  auto* a = static_cast<const unsigned char*>(::mmap(nullptr, n, PROT_READ, MAP_PRIVATE, fd, 0));
  auto* b = static_cast<unsigned char*>(::mmap(nullptr, n, PROT_READ | PROT_WRITE, MAP_PRIVATE, fd, 0));
  ::close(fd);
  ASSERT_NE(a, MAP_FAILED);
  ASSERT_NE(b, MAP_FAILED);
  unsigned sum = 0;
  for (std::size_t i = 0; i < n; i += 4096) sum += a[i] + b[i];
  b[4096 * 3 + 5] = 0xA5;
  ASSERT_EQ(::mprotect(b, n, PROT_READ), 0);
  const long before = rss_kib();

  const avcd::FilePageRelease r = avcd::release_startup_file_pages();
  const long after = rss_kib();
  std::printf("released %zu mappings, %.1f MiB resident before; RSS %ld -> %ld KiB (touched sum %u)\n", r.mappings,
              static_cast<double>(r.bytes) / (1 << 20), before, after, sum);
  ASSERT_TRUE(r.ok);
  EXPECT_GE(r.bytes, n) << "mapping A (8 MiB resident, clean) is released";
  EXPECT_LE(after, before - static_cast<long>(n / 1024)) << "and leaves the resident set";
  EXPECT_EQ(b[4096 * 3 + 5], 0xA5) << "a mapping with a written page keeps its content";
  // Released pages read back from the file, unchanged.
  for (std::size_t i = 0; i < n; i += 4093) ASSERT_EQ(a[i], static_cast<unsigned char>((i % (1 << 16)) * 7 + 3));
  ::munmap(const_cast<unsigned char*>(a), n);
  ::munmap(b, n);
  fs::remove(path);
}

}  // namespace
