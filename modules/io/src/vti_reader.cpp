// VTK XML image data (.vti), point scalars of one component: inline "binary" (base64, raw or
// zlib-compressed in VTK's block format) and "ascii" data arrays. A reader of our own until
// the optional VTK module reads every VTK format (issue 8).
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;

using detail::fileAt;

namespace {

std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\b" + name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : std::string();
}

std::vector<double> numbers(const std::string& s) {
  std::vector<double> v;
  std::istringstream in(s);
  for (double x; in >> x;) v.push_back(x);
  return v;
}

std::vector<std::byte> base64(const std::string& s, std::size_t& pos, std::size_t bytes,
                              const fs::path& file) {
  static const std::string alphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  // `bytes` decoded bytes come from ceil(bytes / 3) * 4 characters (whitespace skipped).
  std::vector<std::byte> out;
  out.reserve(bytes + 2);
  std::uint32_t acc = 0;
  int have = 0;
  std::size_t chars = 0;
  const std::size_t need = (bytes + 2) / 3 * 4;
  while (chars < need) {
    if (pos >= s.size()) throw Error("base64 data ends early", fileAt(file));
    const char c = s[pos++];
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    ++chars;
    if (c == '=') {
      acc <<= 6;
      ++have;
    } else {
      const auto k = alphabet.find(c);
      if (k == std::string::npos) throw Error("bad base64 character", fileAt(file));
      acc = (acc << 6) | static_cast<std::uint32_t>(k);
      ++have;
    }
    if (have == 4) {
      for (int i = 2; i >= 0; --i) out.push_back(static_cast<std::byte>((acc >> (8 * i)) & 0xff));
      acc = 0;
      have = 0;
    }
  }
  out.resize(bytes);
  return out;
}

template <class T>
T read(const std::vector<std::byte>& b, std::size_t at) {
  if (at > b.size() || b.size() - at < sizeof(T)) throw Error("a data header is truncated");
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}

}  // namespace

bool isVtiFile(const fs::path& file) {
  return detail::hasSuffix(file, ".vti");
}

namespace {

std::shared_ptr<Volume> readVti(const fs::path& file) {
  // Inline data makes a VTI as large as its volume: bounded by the memory budget.
  const std::string text = readTextFile(file, memoryBudget(), "VTI file");
  auto tagOf = [&](const std::string& name) {
    const auto b = text.find("<" + name);
    if (b == std::string::npos) return std::string();
    return text.substr(b, text.find('>', b) - b + 1);
  };
  const std::string vtk = tagOf("VTKFile"), image = tagOf("ImageData");
  if (vtk.empty() || attribute(vtk, "type") != "ImageData" || image.empty()) {
    throw Error("not a VTK XML ImageData file", fileAt(file));
  }
  if (attribute(vtk, "byte_order") == "BigEndian") {
    throw Error("big-endian .vti files are not supported", fileAt(file));
  }
  const bool header64 = attribute(vtk, "header_type") == "UInt64";
  const std::string compressor = attribute(vtk, "compressor");
  if (!compressor.empty() && compressor != "vtkZLibDataCompressor") {
    throw Error("compressor " + compressor + " is not supported (only zlib)", fileAt(file));
  }
  const auto extent = numbers(attribute(image, "WholeExtent"));
  if (extent.size() != 6) throw Error("WholeExtent needs six numbers", fileAt(file));
  glm::i64vec3 dims64;
  for (int i = 0; i < 3; ++i) {
    const double lo = extent[static_cast<std::size_t>(2 * i)];
    const double hi = extent[static_cast<std::size_t>(2 * i + 1)];
    if (lo != std::floor(lo) || hi != std::floor(hi) || std::abs(lo) > 2.0e9 ||
        std::abs(hi) > 2.0e9) {
      throw Error("WholeExtent must be integers within +-2e9", fileAt(file));
    }
    dims64[i] = static_cast<std::int64_t>(hi - lo) + 1;
  }
  auto spacing = numbers(attribute(image, "Spacing"));
  auto origin = numbers(attribute(image, "Origin"));
  auto direction = numbers(attribute(image, "Direction"));
  if (spacing.size() != 3) spacing = {1, 1, 1};
  if (origin.size() != 3) origin = {0, 0, 0};
  if (direction.size() != 9) direction = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  // The point scalars: the PointData's Scalars array, else its first array.
  const auto pointData = text.find("<PointData");
  if (pointData == std::string::npos) throw Error("no PointData", fileAt(file));
  const std::string pd = text.substr(pointData, text.find('>', pointData) - pointData + 1);
  const std::string wanted = attribute(pd, "Scalars");
  std::size_t arrayAt = text.find("<DataArray", pointData);
  while (arrayAt != std::string::npos && !wanted.empty()) {
    const std::string tag = text.substr(arrayAt, text.find('>', arrayAt) - arrayAt + 1);
    if (attribute(tag, "Name") == wanted) break;
    arrayAt = text.find("<DataArray", arrayAt + 1);
  }
  if (arrayAt == std::string::npos) throw Error("no point scalars", fileAt(file));
  const std::string tag = text.substr(arrayAt, text.find('>', arrayAt) - arrayAt + 1);
  const std::string comps = attribute(tag, "NumberOfComponents");
  if (!comps.empty() && comps != "1") {
    throw Error("point scalars with " + comps + " components are not supported", fileAt(file));
  }
  const std::string type = attribute(tag, "type");
  VoxelFormat format;
  std::size_t width;
  if (type == "UInt8") {
    format = VoxelFormat::U8, width = 1;
  } else if (type == "UInt16") {
    format = VoxelFormat::U16, width = 2;
  } else if (type == "Int16") {
    format = VoxelFormat::I16, width = 2;
  } else if (type == "Float32") {
    format = VoxelFormat::F32, width = 4;
  } else {
    throw Error("DataArray type " + type + " is not supported (UInt8, UInt16, Int16, Float32)",
                fileAt(file));
  }
  const std::size_t count = checkedVoxelCount(dims64, format, file.string());
  const glm::ivec3 dims(dims64);
  const std::size_t bytes = count * width;
  // Every size below comes from the file: none may exceed what the file could hold (base64
  // packs 3 bytes in 4 characters, ascii needs 2 characters a value, zlib at most ~1032:1).
  const std::uint64_t textBytes = text.size();
  auto cannotHold = [&](std::uint64_t asked, const std::string& what) {
    return Error(what + " needs " + std::to_string(asked) + " bytes, more than the " +
                     std::to_string(textBytes) + "-byte file can hold",
                 fileAt(file));
  };
  requireMemory(bytes, "'" + file.string() + "' (" + std::to_string(dims.x) + " x " +
                           std::to_string(dims.y) + " x " + std::to_string(dims.z) + " voxels)");
  const std::string fmt = attribute(tag, "format");
  std::size_t pos = text.find('>', arrayAt) + 1;
  std::vector<std::byte> data;
  if (fmt == "ascii") {
    if (count > textBytes / 2 + 1) throw cannotHold(count * 2 - 1, "the ascii data");
    std::istringstream values(text.substr(pos, text.find("</DataArray>", pos) - pos));
    data.resize(bytes);
    for (std::size_t i = 0; i < count; ++i) {
      double v;
      if (!(values >> v)) throw Error("ascii data holds fewer values than voxels", fileAt(file));
      const double lo = format == VoxelFormat::U8    ? 0.0
                        : format == VoxelFormat::U16 ? 0.0
                        : format == VoxelFormat::I16 ? -32768.0
                                                     : -3.4028234663852886e38;
      const double hi = format == VoxelFormat::U8    ? 255.0
                        : format == VoxelFormat::U16 ? 65535.0
                        : format == VoxelFormat::I16 ? 32767.0
                                                     : 3.4028234663852886e38;
      if (std::isfinite(v) && (v < lo || v > hi)) {
        throw Error("ascii value " + std::to_string(v) + " (value " + std::to_string(i) +
                        ") is outside the range of " + type,
                    fileAt(file));
      }
      if (!std::isfinite(v) && format != VoxelFormat::F32) {
        throw Error("ascii value " + std::to_string(i) + " is not a number, in " + type + " data",
                    fileAt(file));
      }
      if (format == VoxelFormat::U8) data[i] = static_cast<std::byte>(static_cast<std::uint8_t>(v));
      if (format == VoxelFormat::U16) {
        const auto x = static_cast<std::uint16_t>(v);
        std::memcpy(data.data() + 2 * i, &x, 2);
      }
      if (format == VoxelFormat::I16) {
        const auto x = static_cast<std::int16_t>(v);
        std::memcpy(data.data() + 2 * i, &x, 2);
      }
      if (format == VoxelFormat::F32) {
        const auto x = static_cast<float>(v);
        std::memcpy(data.data() + 4 * i, &x, 4);
      }
    }
  } else if (fmt == "binary") {
    const std::size_t word = header64 ? 8 : 4;
    auto headerWord = [&](const std::vector<std::byte>& h, std::size_t k) -> std::size_t {
      return header64 ? static_cast<std::size_t>(read<std::uint64_t>(h, k * 8))
                      : read<std::uint32_t>(h, k * 4);
    };
    if (compressor.empty()) {
      // One base64 stream: a size word, then the data.
      if ((word + bytes) / 3 * 4 > textBytes) throw cannotHold(word + bytes, "the binary data");
      const auto all = base64(text, pos, word + bytes, file);
      if (headerWord(all, 0) != bytes)
        throw Error("the data size does not match the extent", fileAt(file));
      data.assign(all.begin() + static_cast<std::ptrdiff_t>(word), all.end());
    } else {
      // Two base64 streams: the block header (count, block size, last block size, compressed
      // sizes), then the compressed blocks.
      std::size_t probe = pos;
      const auto first = base64(text, probe, word, file);
      const std::size_t blocks = headerWord(first, 0);
      const std::uint64_t headerBytes =
          checkedProduct({static_cast<std::int64_t>(word),
                          static_cast<std::int64_t>(std::min<std::uint64_t>(blocks, 1ull << 40)) + 3},
                         file.string() + ": the block header");
      if (headerBytes / 3 * 4 > textBytes) throw cannotHold(headerBytes, "the block header");
      const auto header = base64(text, pos, headerBytes, file);
      const std::size_t blockSize = headerWord(header, 1), last = headerWord(header, 2);
      std::uint64_t compressed = 0;
      for (std::size_t k = 0; k < blocks; ++k) {
        compressed = checkedSum(compressed, headerWord(header, 3 + k), file.string());
      }
      if (compressed / 3 * 4 > textBytes) throw cannotHold(compressed, "the compressed blocks");
      if (blocks == 0 && bytes > 0) throw Error("the block header holds no blocks", fileAt(file));
      const auto packed = base64(text, pos, compressed, file);
      data.resize(bytes);
      std::size_t inAt = 0, outAt = 0;
      for (std::size_t k = 0; k < blocks; ++k) {
        uLongf produced = static_cast<uLongf>(k + 1 == blocks && last ? last : blockSize);
        if (produced > bytes || outAt + produced > bytes)
          throw Error("compressed blocks exceed the extent", fileAt(file));
        const std::size_t size = headerWord(header, 3 + k);
        if (uncompress(reinterpret_cast<Bytef*>(data.data() + outAt), &produced,
                       reinterpret_cast<const Bytef*>(packed.data() + inAt),
                       static_cast<uLong>(size)) != Z_OK) {
          throw Error("a compressed block is corrupt", fileAt(file));
        }
        inAt += size;
        outAt += produced;
      }
      if (outAt != bytes) throw Error("the data size does not match the extent", fileAt(file));
    }
  } else {
    throw Error("DataArray format " + quoteExcerpt(fmt) + " is not supported (binary, ascii)", fileAt(file));
  }
  auto volume = std::make_shared<Volume>(dims, format, std::move(data));
  volume->setSpacing({spacing[0], spacing[1], spacing[2]});
  // Origin is the first point (a voxel centre); voxflow's model places the box corner.
  glm::dmat4 model(1.0);
  for (int c = 0; c < 3; ++c) {
    model[c] = glm::dvec4(direction[static_cast<std::size_t>(c)],
                          direction[static_cast<std::size_t>(3 + c)],
                          direction[static_cast<std::size_t>(6 + c)], 0.0);
  }
  glm::dvec3 corner(origin[0], origin[1], origin[2]);
  for (int c = 0; c < 3; ++c) {
    corner += glm::dvec3(model[c]) * ((extent[static_cast<std::size_t>(2 * c)] - 0.5) *
                                      spacing[static_cast<std::size_t>(c)]);
  }
  model[3] = glm::dvec4(corner, 1.0);
  volume->setModelMatrix(model);
  volume->computeRanges();
  return volume;
}

}  // namespace

std::shared_ptr<Volume> readVtiVolume(const fs::path& file) {
  return withErrorContext(fileAt(file), [&] { return readVti(file); });
}

}  // namespace voxflow::io
