#include "header_fields.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io::detail {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

void swapBytes(std::vector<std::byte>& data, std::size_t width) {
  if (width < 2) return;
  for (std::size_t i = 0; i + width <= data.size(); i += width) {
    std::reverse(data.begin() + static_cast<std::ptrdiff_t>(i),
                 data.begin() + static_cast<std::ptrdiff_t>(i + width));
  }
}

std::int64_t oneInteger(const std::string& s, const fs::path& file, int line,
                        const std::string& field, double lo, double hi) {
  const std::vector<double> v = parseNumbers(s, file, line, field);
  if (v.size() != 1 || !(v[0] >= lo && v[0] <= hi) || v[0] != std::floor(v[0])) {
    throw Error("'" + field + "' must be one whole number from " +
                    std::to_string(std::int64_t(lo)) + " to " + std::to_string(std::int64_t(hi)) +
                    ", got " + quoteExcerpt(s),
                fileAt(file, line));
  }
  return static_cast<std::int64_t>(v[0]);
}

std::string dimsText(const glm::i64vec3& d) {
  return std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z);
}

namespace {
// The data bytes to skip before the voxels, with the file's length checked against the header
// where it is known.
std::uint64_t checkedSkip(ByteSource& source, const fs::path& dataFile, const fs::path& header,
                          std::int64_t byteSkip, std::uint64_t expected, const std::string& says) {
  const std::string name = "'" + dataFile.filename().string() + "'";
  auto mismatch = [&](std::uint64_t holds) {
    return Error(name + " holds " + std::to_string(holds) + " bytes but the header says " + says,
                 fileAt(header));
  };
  std::uint64_t skip = 0;
  if (byteSkip == -1) {
    if (!source.knownSize()) {
      throw Error("'byte skip: -1' needs plain data in a regular file", fileAt(header));
    }
    if (*source.knownSize() < expected) throw mismatch(*source.knownSize());
    skip = *source.knownSize() - expected;
  } else if (byteSkip < 0) {
    throw Error("'byte skip' must be -1 or at least 0", fileAt(header));
  } else {
    skip = static_cast<std::uint64_t>(byteSkip);
  }
  const std::uint64_t need = checkedSum(skip, expected, header.string());
  if (source.knownSize() && *source.knownSize() != need) {
    throw mismatch(*source.knownSize() - std::min(skip, *source.knownSize()));
  }
  return skip;
}
}  // namespace

std::optional<std::uint64_t> locateVoxelBytes(const fs::path& dataFile, const fs::path& header,
                                              ByteSource::Encoding encoding, std::uint64_t offset,
                                              std::int64_t byteSkip, std::uint64_t expected,
                                              const std::string& says) {
  ByteSource source(dataFile, header, encoding, offset);
  if (source.compressed() || !source.knownSize()) return std::nullopt;
  return offset + checkedSkip(source, dataFile, header, byteSkip, expected, says);
}

std::vector<std::byte> readVoxelBytes(const fs::path& dataFile, const fs::path& header,
                                      ByteSource::Encoding encoding, std::uint64_t offset,
                                      std::int64_t byteSkip, std::uint64_t expected,
                                      const std::string& says) {
  ByteSource source(dataFile, header, encoding, offset);
  const std::string name = "'" + dataFile.filename().string() + "'";
  auto mismatch = [&](std::uint64_t holds) {
    return Error(name + " holds " + std::to_string(holds) + " bytes but the header says " + says,
                 fileAt(header));
  };
  const std::uint64_t skip = checkedSkip(source, dataFile, header, byteSkip, expected, says);
  requireMemory(expected, name + " (" + says + ")");
  if (source.skip(skip) < skip) throw mismatch(0);
  std::vector<std::byte> bytes;
  source.read(bytes, expected);
  if (bytes.size() < expected) {
    if (source.compressed()) {
      throw Error("gzip data holds " + std::to_string(bytes.size()) +
                      " bytes but the header says " + std::to_string(expected),
                  fileAt(dataFile));
    }
    throw mismatch(bytes.size());
  }
  source.expectEnd(expected);
  return bytes;
}

std::shared_ptr<Volume> makeVolume(const glm::i64vec3& dims, VoxelFormat format,
                                   std::vector<std::byte> bytes, const fs::path& dataFile,
                                   const fs::path& header) {
  const std::size_t expected =
      checkedVoxelCount(dims, format, header.string()) * bytesPerVoxel(format);
  if (bytes.size() != expected) {
    throw Error("'" + dataFile.filename().string() + "' holds " + std::to_string(bytes.size()) +
                    " bytes but the header says " + dimsText(dims) + " voxels of " +
                    toString(format) + " = " + std::to_string(expected) + " bytes",
                fileAt(header));
  }
  return std::make_shared<Volume>(glm::ivec3(dims), format, std::move(bytes));
}

std::vector<double> parseNumbers(const std::string& s, const fs::path& file, int line,
                                 const std::string& field) {
  std::vector<double> out;
  std::string token;
  std::istringstream in(s);
  while (in >> token) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      throw Error("'" + field + "': " + quoteExcerpt(token) + " is not a number",
                  fileAt(file, line));
    }
  }
  return out;
}

}  // namespace voxflow::io::detail
