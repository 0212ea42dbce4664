#pragma once
// Bounded reading of volume files (issue 15, docs/user-guide.md "Bad input"). A reader takes
// the header first, then exactly the bytes the header says and no more: gzip streams are
// inflated on demand, FIFOs and devices are read as streams, and nothing is allocated before
// its size has been checked against the file's real length and the memory budget.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace voxflow::io::detail {

class ByteSource {
 public:
  enum class Encoding {
    Detect,  // gzip when the data starts with gzip's magic bytes, else plain
    Plain,   // bytes as they are (a raw volume may start with any two bytes)
    Gzip,    // must be gzip
  };
  // Opens `file` at byte `offset` (a NRRD's data after its header); errors name `reportAs`
  // (default: the file itself) and say "not found", "is a folder" or "cannot be read".
  explicit ByteSource(const std::filesystem::path& file,
                      const std::filesystem::path& reportAs = {},
                      Encoding encoding = Encoding::Detect, std::uint64_t offset = 0);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  bool compressed() const { return compressed_; }
  // The byte count of a plain regular file; nullopt for gzip streams, FIFOs and devices.
  std::optional<std::uint64_t> knownSize() const { return knownSize_; }
  // Appends up to `n` bytes to `out`; fewer only at the end of the data. Checks `n` against
  // the memory budget and, for plain regular files, the bytes that remain.
  std::size_t read(std::vector<std::byte>& out, std::uint64_t n);
  // Reads and discards `n` bytes; returns how many there were.
  std::uint64_t skip(std::uint64_t n);
  // Whether the data has ended (reads at most one byte ahead).
  bool atEnd();
  // Throws "holds more data than the header says (N bytes)" unless the data has ended; for
  // plain regular files trailing bytes are harmless (they are never read) and allowed.
  void expectEnd(std::uint64_t headerSays);
  std::uint64_t consumed() const { return consumed_; }
  const std::filesystem::path& reportAs() const { return reportAs_; }

 private:
  std::size_t readRaw(std::byte* dst, std::size_t n);
  std::filesystem::path file_, reportAs_;
  int fd_ = -1;
  void* gz_ = nullptr;  // gzFile, for gzip data only
  bool compressed_ = false;
  std::optional<std::uint64_t> knownSize_;
  std::uint64_t consumed_ = 0;
  std::optional<std::byte> peeked_;
  std::vector<std::byte> sniffed_;  // a stream's first bytes, read to detect gzip
};

}  // namespace voxflow::io::detail
