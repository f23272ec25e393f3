// Reading an .avcm file into a fixed arena (OS code, so it lives in hal/, not in src/). Header-only
// (target avc::hal_model_file); avcd and the host model tools share it:
//
//   avc::hal::ModelFile file(8u << 20);         // start-up: reserve the arena (one allocation)
//   char msg[256];
//   if (file.load("models/default.avcm", msg) != avc::Status::Ok) { log(msg); exit(1); }
//   avc::bow::Classifier clf(limits);             // start-up
//   clf.load(file.view(), file.path(), msg);      // builds the KD-tree
//
// One read() loop into the arena, then model::load_model() validates the bytes in place. The
// arena is 64-byte aligned, so every section (16-byte aligned offsets) is aligned in memory too.
//
// avcd maps the file instead (`ModelFile file(ModelFile::kMapped)`): a read-only private mapping
// (page-aligned, so the sections are aligned too), validated in place the same way. Its pages
// are the page cache's, not a private copy: what only the validation read (the content hash
// over every byte) leaves the resident set again with avcd's start-up page release
// (tools/avcd/app/memory_trim.hpp), and the sections the configured head never reads (the VFH
// database under the SVM head: 1.1 of the default model's 1.2 MB) never come back. A mapped
// model must be replaced by renaming a new file over it (install(1), mv), never rewritten in
// place: truncating a mapped file makes the next read of a lost page fail (SIGBUS), as with a
// shared library (docs/deploy.md).
#pragma once
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <span>
#include <string>

#include "avc/common/status.hpp"
#include "avc/model/model_view.hpp"

namespace avc::hal {

class ModelFile {
 public:
  /// ModelFile(kMapped): load() maps the file read-only instead of copying it (any size).
  static constexpr std::size_t kMapped = 0;
  /// Reserves an arena for files up to max_bytes (kMapped: no arena, load() maps the file).
  explicit ModelFile(std::size_t max_bytes)
      : arena_(max_bytes == kMapped ? nullptr
                                    : static_cast<std::uint8_t*>(::operator new (max_bytes, std::align_val_t{64}))),
        capacity_(max_bytes) {}
  ~ModelFile() {
    unmap();
    if (arena_) ::operator delete (arena_, std::align_val_t{64});
  }
  ModelFile(const ModelFile&) = delete;
  ModelFile& operator=(const ModelFile&) = delete;

  /// @brief Reads `path` into the arena and validates it.
  /// @return Ok; NotFound / IoError (message has strerror); Overflow (file larger than the
  /// arena); or load_model()'s status (Corrupt, Unsupported, Mismatch) with its message.
  Status load(const char* path, std::span<char> message) {
    unmap();
    path_ = path;
    size_ = 0;
    view_ = model::ModelView{};
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      const int e = errno;
      say(message, "model '%s': cannot open: %s", path, std::strerror(e));
      return e == ENOENT ? Status::NotFound : Status::IoError;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      say(message, "model '%s': not a regular file", path);
      return Status::IoError;
    }
    if (capacity_ == kMapped) return map(fd, static_cast<std::size_t>(st.st_size), message);
    if (static_cast<std::uint64_t>(st.st_size) > capacity_) {
      ::close(fd);
      say(message, "model '%s': %lld bytes, larger than the %zu-byte model arena", path,
          static_cast<long long>(st.st_size), capacity_);
      return Status::Overflow;
    }
    std::size_t got = 0;
    const auto want = static_cast<std::size_t>(st.st_size);
    while (got < want) {
      const ssize_t n = ::read(fd, arena_ + got, want - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int e = errno;
        ::close(fd);
        say(message, "model '%s': read failed after %zu of %zu bytes: %s", path, got, want,
            n == 0 ? "unexpected end of file" : std::strerror(e));
        return Status::IoError;
      }
      got += static_cast<std::size_t>(n);
    }
    ::close(fd);
    size_ = got;
    return model::load_model(bytes(), path_.c_str(), &view_, message);
  }

  std::span<const std::uint8_t> bytes() const { return {mapped_ ? mapped_ : arena_, size_}; }
  bool mapped() const { return mapped_ != nullptr; }
  const model::ModelView& view() const { return view_; }
  const char* path() const { return path_.c_str(); }

 private:
  /// load(), kMapped: maps the open `fd` of `size` bytes (closes it), validates in place.
  Status map(int fd, std::size_t size, std::span<char> message) {
    if (size == 0) {
      ::close(fd);
      return model::load_model({}, path_.c_str(), &view_, message);  // says what an empty file lacks
    }
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    const int e = errno;
    ::close(fd);
    if (p == MAP_FAILED) {
      say(message, "model '%s': cannot map %zu bytes: %s", path_.c_str(), size, std::strerror(e));
      return Status::IoError;
    }
    mapped_ = static_cast<const std::uint8_t*>(p);
    size_ = size;
    return model::load_model(bytes(), path_.c_str(), &view_, message);
  }
  void unmap() {
    if (mapped_) ::munmap(const_cast<std::uint8_t*>(mapped_), size_);
    mapped_ = nullptr;
  }
  template <class... A>
  static void say(std::span<char> message, const char* fmt, A... a) {
    if (!message.empty()) std::snprintf(message.data(), message.size(), fmt, a...);
  }
  std::uint8_t* arena_;
  const std::uint8_t* mapped_ = nullptr;  ///< kMapped: the file's read-only mapping
  std::size_t capacity_;
  std::size_t size_ = 0;
  std::string path_;
  model::ModelView view_;
};

}  // namespace avc::hal
