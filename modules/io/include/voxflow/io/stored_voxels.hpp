#pragma once
// The voxel types files store and their conversion to the types a Volume holds: u8, u16, i16
// and f32 are kept, every other type (and any scaling) becomes f32. One converter for every
// reader (NIfTI, CCP4/MRC, NRRD, and the optional modules' DICOM), so the same stored type reads
// the same everywhere.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {

enum class StoredType { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };

std::size_t storedBytes(StoredType t);
std::string toString(StoredType t);  // "uint8", "int8", ..., "float32", "float64"

struct Scaling {
  double slope = 1.0;
  double intercept = 0.0;
  // f32 even when unscaled: the slices of one volume that scale differently (DICOM).
  bool toFloat = false;
  bool identity() const { return slope == 1.0 && intercept == 0.0 && !toFloat; }
};

struct ConvertedVoxels {
  VoxelFormat format;
  std::vector<std::byte> bytes;
  std::vector<std::uint8_t> colour;  // RGBA8 per voxel for a colour choice, else empty
};

// A colour channel's value as 8 bits: `value` over its type's largest value `full` (1 for
// floats), clamped to [0, 1]; non-finite is 0. And the luminance of RGB (Rec. 709 weights), the
// scalar of an RGB colour volume. The one rule for every reader that keeps colour.
std::uint8_t colourByte(double value, double full);
inline double luminance(double r, double g, double b) {
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

// The format convertVoxels gives `type` scaled by `scaling`: u8, u16, i16 and f32 kept when
// unscaled, f32 otherwise.
VoxelFormat convertedFormat(StoredType type, const Scaling& scaling);

// The volume of `dims` holding `voxels` (and their colour, if any).
std::shared_ptr<Volume> makeVolume(glm::ivec3 dims, ConvertedVoxels&& voxels);

// Converts `count` voxels of `type` at `src` (byte-swapped when `swap`), scaled as `scaling`
// says. Checks the memory budget first; `file` names the source in errors.
ConvertedVoxels convertVoxels(const std::byte* src, std::size_t count, StoredType type, bool swap,
                              Scaling scaling, const std::filesystem::path& file);

// One scalar per voxel from voxels of `components` values: voxel v's component c is the value
// at src + (v * voxelStride + c * componentStride) * storedBytes(type). `choice` picks a
// component (its type kept as convertVoxels keeps it), the magnitude (f32) or the colour (the
// RGB(A) in [0, 1] as RGBA8: integers over their type's largest value, floats as they are,
// clamped; the scalar is the alpha, kept as component 3, or the luminance of RGB, f32); Scalar
// is an error naming the count.
ConvertedVoxels convertComponent(const std::byte* src, std::size_t count, int components,
                                 std::size_t voxelStride, std::size_t componentStride,
                                 StoredType type, bool swap, Scaling scaling,
                                 const ComponentChoice& choice, const std::filesystem::path& file);

}  // namespace voxflow::io
