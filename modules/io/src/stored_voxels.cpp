#include "voxflow/io/stored_voxels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io {

std::size_t storedBytes(StoredType t) {
  switch (t) {
    case StoredType::U8:
    case StoredType::I8:
      return 1;
    case StoredType::U16:
    case StoredType::I16:
      return 2;
    case StoredType::U32:
    case StoredType::I32:
    case StoredType::F32:
      return 4;
    case StoredType::U64:
    case StoredType::I64:
    case StoredType::F64:
      return 8;
  }
  return 0;
}

std::string toString(StoredType t) {
  switch (t) {
    case StoredType::U8:
      return "uint8";
    case StoredType::I8:
      return "int8";
    case StoredType::U16:
      return "uint16";
    case StoredType::I16:
      return "int16";
    case StoredType::U32:
      return "uint32";
    case StoredType::I32:
      return "int32";
    case StoredType::U64:
      return "uint64";
    case StoredType::I64:
      return "int64";
    case StoredType::F32:
      return "float32";
    case StoredType::F64:
      return "float64";
  }
  return "?";
}

namespace {

template <class T>
double load(const std::byte* p, bool swap) {
  std::byte tmp[sizeof(T)];
  std::memcpy(tmp, p, sizeof(T));
  if (swap) std::reverse(tmp, tmp + sizeof(T));
  T v;
  std::memcpy(&v, tmp, sizeof(T));
  return static_cast<double>(v);
}

double valueAt(const std::byte* p, StoredType t, bool swap) {
  switch (t) {
    case StoredType::U8:
      return load<std::uint8_t>(p, false);
    case StoredType::I8:
      return load<std::int8_t>(p, false);
    case StoredType::U16:
      return load<std::uint16_t>(p, swap);
    case StoredType::I16:
      return load<std::int16_t>(p, swap);
    case StoredType::U32:
      return load<std::uint32_t>(p, swap);
    case StoredType::I32:
      return load<std::int32_t>(p, swap);
    case StoredType::U64:
      return load<std::uint64_t>(p, swap);
    case StoredType::I64:
      return load<std::int64_t>(p, swap);
    case StoredType::F32:
      return load<float>(p, swap);
    case StoredType::F64:
      return load<double>(p, swap);
  }
  return 0.0;
}

}  // namespace

VoxelFormat convertedFormat(StoredType type, const Scaling& scaling) {
  if (!scaling.identity()) return VoxelFormat::F32;
  switch (type) {
    case StoredType::U8:
      return VoxelFormat::U8;
    case StoredType::I16:
      return VoxelFormat::I16;
    case StoredType::U16:
      return VoxelFormat::U16;
    default:
      return VoxelFormat::F32;
  }
}

ConvertedVoxels convertVoxels(const std::byte* src, std::size_t count, StoredType type, bool swap,
                              Scaling scaling, const std::filesystem::path& file) {
  const std::size_t w = storedBytes(type);
  requireMemory(checkedProduct({static_cast<std::int64_t>(count), 4}, file.string()),
                "the voxels of '" + file.string() + "'");
  ConvertedVoxels c;
  const bool keep = scaling.identity() && (type == StoredType::U8 || type == StoredType::I16 ||
                                           type == StoredType::U16 || type == StoredType::F32);
  if (keep) {
    c.format = convertedFormat(type, scaling);
    c.bytes.assign(src, src + count * w);
    if (swap && w > 1) {
      for (std::size_t i = 0; i < count; ++i) {
        std::reverse(c.bytes.begin() + static_cast<std::ptrdiff_t>(i * w),
                     c.bytes.begin() + static_cast<std::ptrdiff_t>((i + 1) * w));
      }
    }
    return c;
  }
  c.format = VoxelFormat::F32;
  c.bytes.resize(count * 4);
  for (std::size_t i = 0; i < count; ++i) {
    const double v = valueAt(src + i * w, type, swap);
    const float f =
        static_cast<float>(scaling.identity() ? v : v * scaling.slope + scaling.intercept);
    std::memcpy(c.bytes.data() + i * 4, &f, 4);
  }
  return c;
}

ConvertedVoxels convertComponent(const std::byte* src, std::size_t count, int components,
                                 std::size_t voxelStride, std::size_t componentStride,
                                 StoredType type, bool swap, Scaling scaling,
                                 const ComponentChoice& choice, const std::filesystem::path& file) {
  using Kind = ComponentChoice::Kind;
  choice.requireFits(components, fileContext(file.string()));
  if (components == 1) return convertVoxels(src, count, type, swap, scaling, file);
  const std::size_t w = storedBytes(type);
  if (choice.kind == Kind::Index) {
    requireMemory(checkedProduct({static_cast<std::int64_t>(count), static_cast<std::int64_t>(w)},
                                 file.string()),
                  "component " + std::to_string(choice.index) + " of '" + file.string() + "'");
    std::vector<std::byte> gathered(count * w);
    const std::size_t offset = static_cast<std::size_t>(choice.index) * componentStride;
    for (std::size_t v = 0; v < count; ++v) {
      std::memcpy(gathered.data() + v * w, src + (v * voxelStride + offset) * w, w);
    }
    return convertVoxels(gathered.data(), count, type, swap, scaling, file);
  }
  if (choice.kind == Kind::Colour) {
    requireMemory(checkedProduct({static_cast<std::int64_t>(count), 8}, file.string()),
                  "the colour of '" + file.string() + "'");
    // Integers over their type's largest value; floats are taken as [0, 1].
    const double full = type == StoredType::U8    ? 255.0
                        : type == StoredType::I8  ? 127.0
                        : type == StoredType::U16 ? 65535.0
                        : type == StoredType::I16 ? 32767.0
                        : type == StoredType::U32 ? 4294967295.0
                        : type == StoredType::I32 ? 2147483647.0
                        : type == StoredType::U64 ? 18446744073709551615.0
                        : type == StoredType::I64 ? 9223372036854775807.0
                                                  : 1.0;
    std::vector<std::uint8_t> rgba(count * 4, 255);
    std::vector<float> lumas(components == 3 ? count : 0);
    for (std::size_t v = 0; v < count; ++v) {
      double rgb[3];
      for (int k = 0; k < 3; ++k) {
        rgb[k] =
            valueAt(src + (v * voxelStride + static_cast<std::size_t>(k) * componentStride) * w,
                    type, swap);
        rgba[v * 4 + static_cast<std::size_t>(k)] = colourByte(rgb[k], full);
      }
      if (components == 3) {
        const double y = luminance(rgb[0], rgb[1], rgb[2]);
        lumas[v] = static_cast<float>(
            scaling.identity() && !scaling.toFloat ? y : y * scaling.slope + scaling.intercept);
      }
    }
    ConvertedVoxels c;
    if (components == 4) {
      ComponentChoice alpha;
      alpha.kind = Kind::Index;
      alpha.index = 3;
      c = convertComponent(src, count, components, voxelStride, componentStride, type, swap,
                           scaling, alpha, file);
    } else {
      c.format = VoxelFormat::F32;
      c.bytes.resize(count * 4);
      std::memcpy(c.bytes.data(), lumas.data(), count * 4);
    }
    c.colour = std::move(rgba);
    return c;
  }
  requireMemory(checkedProduct({static_cast<std::int64_t>(count), 4}, file.string()),
                "the magnitude of '" + file.string() + "'");
  ConvertedVoxels c;
  c.format = VoxelFormat::F32;
  c.bytes.resize(count * 4);
  for (std::size_t v = 0; v < count; ++v) {
    double sum = 0.0;
    for (int k = 0; k < components; ++k) {
      const double x =
          valueAt(src + (v * voxelStride + static_cast<std::size_t>(k) * componentStride) * w, type,
                  swap) *
              scaling.slope +
          scaling.intercept;
      sum += x * x;
    }
    const float f = static_cast<float>(std::sqrt(sum));
    std::memcpy(c.bytes.data() + v * 4, &f, 4);
  }
  return c;
}

std::uint8_t colourByte(double value, double full) {
  const double unit = std::isfinite(value) ? std::clamp(value / full, 0.0, 1.0) : 0.0;
  return static_cast<std::uint8_t>(std::lround(unit * 255.0));
}

std::shared_ptr<Volume> makeVolume(glm::ivec3 dims, ConvertedVoxels&& voxels) {
  auto volume = std::make_shared<Volume>(dims, voxels.format, std::move(voxels.bytes));
  if (!voxels.colour.empty()) volume->setColour(std::move(voxels.colour));
  return volume;
}

}  // namespace voxflow::io
