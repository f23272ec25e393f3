// .avcf writer (layout: src/avc/rec/formats.hpp; docs/formats.md).
#include "hal/frames_file.hpp"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace avc::hal {
namespace {

/// Writes all of `iov` (retrying short writes and EINTR). @return 0 or errno.
int write_all(int fd, struct iovec* iov, int n) {
  while (n > 0) {
    const ssize_t w = ::writev(fd, iov, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (w == 0) return EIO;
    std::size_t left = static_cast<std::size_t>(w);
    while (n > 0 && left >= iov->iov_len) {
      left -= iov->iov_len;
      ++iov;
      --n;
    }
    if (n > 0) {
      iov->iov_base = static_cast<char*>(iov->iov_base) + left;
      iov->iov_len -= left;
    }
  }
  return 0;
}

}  // namespace

FramesWriter::~FramesWriter() { (void)close(false); }

Status FramesWriter::fail(const char* what, int e) {
  errno_ = e;
  err_.set("%s: %s: %s (errno %d)", path_.c_str(), what, std::strerror(e), e);
  return e == ENOENT ? Status::NotFound : Status::IoError;
}

Status FramesWriter::open(std::string_view path, const rec::FramesHeader& h) {
  (void)close(false);
  err_.clear();
  errno_ = 0;
  path_.assign(path);
  if (h.width == 0 || h.height == 0 || h.pixel_format != rec::kPixelGray8) {
    err_.set("%s: frames must be GRAY8 with a non-zero size (got %ux%u, format %u)", path_.c_str(), h.width, h.height,
             h.pixel_format);
    return Status::InvalidArgument;
  }
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return fail("cannot create frame file", errno);
  fd_ = fd;
  header_ = h;
  frames_ = 0;
  bytes_written_ = 0;
  std::array<std::uint8_t, rec::kFileHeaderBytes> hdr{};
  rec::build_frames_header(h, hdr);
  struct iovec iov[1] = {{hdr.data(), hdr.size()}};
  if (const int e = write_all(fd_, iov, 1)) return fail("write failed", e);
  bytes_written_ = hdr.size();
  return Status::Ok;
}

Status FramesWriter::append(std::uint64_t t_ns, std::uint32_t index, std::span<const std::uint8_t> pixels) {
  if (fd_ < 0) {
    err_.set("%s: frame file is not open", path_.c_str());
    return Status::Closed;
  }
  if (pixels.size() != rec::frame_payload_bytes(header_)) {
    err_.set("%s: frame of %zu bytes, the file's frames have %zu", path_.c_str(), pixels.size(),
             rec::frame_payload_bytes(header_));
    return Status::InvalidArgument;
  }
  std::array<std::uint8_t, rec::kFrameRecordHeaderBytes> rh{};
  rec::build_frame_record({t_ns, index, static_cast<std::uint32_t>(pixels.size())}, rh);
  struct iovec iov[2] = {{rh.data(), rh.size()}, {const_cast<std::uint8_t*>(pixels.data()), pixels.size()}};
  if (const int e = write_all(fd_, iov, 2)) return fail("write failed", e);
  ++frames_;
  bytes_written_ += rh.size() + pixels.size();
  return Status::Ok;
}

Status FramesWriter::close(bool sync) {
  if (fd_ < 0) return Status::Ok;
  Status s = Status::Ok;
  if (sync && ::fsync(fd_) != 0) s = fail("fsync failed", errno);
  ::close(fd_);
  fd_ = -1;
  return s;
}

}  // namespace avc::hal
