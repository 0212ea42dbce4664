#include "byte_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io::detail {

namespace fs = std::filesystem;

namespace {
gzFile asGz(void* p) {
  return static_cast<gzFile>(p);
}
}  // namespace

ByteSource::ByteSource(const fs::path& file, const fs::path& reportAs, Encoding encoding,
                       std::uint64_t offset)
    : file_(file), reportAs_(reportAs.empty() ? file : reportAs) {
  const ErrorContext c = fileAt(reportAs_);
  const std::string name = reportAs_ == file_ ? std::string() : "'" + file_.string() + "' ";
  std::error_code ec;
  const fs::file_status status = fs::status(file_, ec);
  if (!fs::exists(status)) throw Error(name + "not found", c);
  if (fs::is_directory(status)) throw Error(name + "is a folder, not a file", c);
  fd_ = ::open(file_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw Error(name + "cannot be read: " + std::strerror(errno), c);
  struct stat st {};
  const bool regular = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  if (regular) {
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (offset > size) {
      ::close(fd_);
      fd_ = -1;
      throw Error("the data starts at byte " + std::to_string(offset) + " but the file holds " +
                      std::to_string(size),
                  c);
    }
    if (offset > 0) ::lseek(fd_, static_cast<off_t>(offset), SEEK_SET);
    // Sniff the magic on regular files only: a FIFO cannot be rewound.
    unsigned char magic[2] = {};
    const bool gzipMagic = ::pread(fd_, magic, 2, static_cast<off_t>(offset)) == 2 &&
                           magic[0] == 0x1f && magic[1] == 0x8b;
    compressed_ = encoding == Encoding::Gzip || (encoding == Encoding::Detect && gzipMagic);
    if (encoding == Encoding::Gzip && !gzipMagic) {
      ::close(fd_);
      fd_ = -1;
      throw Error("the data is not gzip (no gzip magic bytes)", c);
    }
    if (!compressed_) knownSize_ = size - offset;
  } else {
    compressed_ = encoding == Encoding::Gzip;
    if (encoding == Encoding::Detect) {
      // A stream's first bytes decide; keep what was read for the first read().
      unsigned char magic[2] = {};
      std::size_t got = 0;
      while (got < 2) {
        const ssize_t r = ::read(fd_, magic + got, 2 - got);
        if (r <= 0) break;
        got += static_cast<std::size_t>(r);
      }
      if (got == 2 && magic[0] == 0x1f && magic[1] == 0x8b) {
        throw Error("gzip data from a pipe or device is not supported; save it to a file", c);
      }
      for (std::size_t i = 0; i < got; ++i) sniffed_.push_back(static_cast<std::byte>(magic[i]));
    }
    // The offset of a stream: read and discard below.
  }
  if (compressed_) {
    const int dup = ::dup(fd_);
    gz_ = dup < 0 ? nullptr : gzdopen(dup, "rb");
    if (gz_ == nullptr) {
      if (dup >= 0) ::close(dup);
      ::close(fd_);
      fd_ = -1;
      throw Error(name + "cannot be read", c);
    }
    gzbuffer(asGz(gz_), 1 << 17);
  }
  if (!regular && offset > 0) {
    if (skip(offset) < offset) throw Error("ends before its data starts", c);
    consumed_ = 0;
  }
}

ByteSource::~ByteSource() {
  if (gz_ != nullptr) gzclose(asGz(gz_));
  if (fd_ >= 0) ::close(fd_);
}

std::size_t ByteSource::readRaw(std::byte* dst, std::size_t n) {
  std::size_t got = 0;
  if (peeked_ && n > 0) {
    dst[0] = *peeked_;
    peeked_.reset();
    got = 1;
  }
  while (got < n && !sniffed_.empty()) {
    dst[got++] = sniffed_.front();
    sniffed_.erase(sniffed_.begin());
  }
  while (got < n) {
    const auto chunk = static_cast<unsigned>(std::min<std::size_t>(n - got, 1u << 30));
    long r = 0;
    if (gz_ != nullptr) {
      r = gzread(asGz(gz_), dst + got, chunk);
      if (r < 0) {
        int code = 0;
        const char* msg = gzerror(asGz(gz_), &code);
        throw Error(std::string("gzip data is corrupt (") + (msg ? msg : "zlib error") + ")",
                    fileAt(reportAs_));
      }
      if (r == 0) {
        // gzread returns 0 at the end, also for a stream cut short: say which.
        int code = 0;
        gzerror(asGz(gz_), &code);
        if (code == Z_BUF_ERROR) {
          throw Error("gzip data ends early (truncated file)", fileAt(reportAs_));
        }
      }
    } else {
      r = ::read(fd_, dst + got, chunk);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0)
        throw Error(std::string("reading failed: ") + std::strerror(errno), fileAt(reportAs_));
    }
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  consumed_ += got;
  return got;
}

std::size_t ByteSource::read(std::vector<std::byte>& out, std::uint64_t n) {
  if (knownSize_) n = std::min(n, *knownSize_ - std::min(consumed_, *knownSize_));
  const std::uint64_t total = checkedSum(out.size(), n, reportAs_.string());
  requireMemory(total, "reading '" + reportAs_.string() + "'");
  const std::size_t before = out.size();
  if (knownSize_) {
    out.resize(static_cast<std::size_t>(total));
    const std::size_t got = readRaw(out.data() + before, static_cast<std::size_t>(n));
    out.resize(before + got);
    return got;
  }
  // Streams of unknown length: grow as data arrives, so a header's claim costs nothing until
  // the bytes are really there.
  std::size_t got = 0;
  while (got < n) {
    const std::size_t step = static_cast<std::size_t>(
        std::min<std::uint64_t>(n - got, std::max<std::size_t>(std::size_t{1} << 20, out.size())));
    out.resize(out.size() + step);
    const std::size_t r = readRaw(out.data() + before + got, step);
    got += r;
    out.resize(before + got);
    if (r < step) break;
  }
  return got;
}

std::uint64_t ByteSource::skip(std::uint64_t n) {
  std::vector<std::byte> scratch;
  std::uint64_t done = 0;
  while (done < n) {
    scratch.clear();
    const std::size_t r = read(scratch, std::min<std::uint64_t>(n - done, 1u << 20));
    done += r;
    if (r == 0) break;
  }
  return done;
}

bool ByteSource::atEnd() {
  if (peeked_) return false;
  if (knownSize_) return consumed_ >= *knownSize_;
  std::byte b{};
  if (readRaw(&b, 1) == 0) return true;
  --consumed_;
  peeked_ = b;
  return false;
}

void ByteSource::expectEnd(std::uint64_t headerSays) {
  if (knownSize_) return;
  if (!atEnd()) {
    throw Error("holds more data than the header says (" + std::to_string(headerSays) + " bytes)",
                fileAt(reportAs_));
  }
}

}  // namespace voxflow::io::detail
