#pragma once
// The GL 3D texture of a volume, created once per volume and context and cached on the volume.
#include <memory>

#include "voxflow/core/volume.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow::gl {

struct VolumeTexture {
  std::shared_ptr<Texture> texture;
  // normalised value (the transfer function's [0,1]) = texel * valueMap.x + valueMap.y
  glm::vec2 valueMap{1.0f, 0.0f};
  // True for f32 volumes with NaN/Inf voxels: the texture is then RG32F, R the value (0 where
  // invalid) and G the validity (1 or 0), because GPU filtering spreads NaN unpredictably
  // (llvmpipe returns NaN for samples whose footprint does not even touch the NaN voxel).
  // A sample whose interpolated validity is below 1 touches an invalid voxel and is skipped.
  bool hasInvalidVoxels = false;
  bool widened = false;
  std::uint64_t context = 0;  // the identity of the context it lives in
};

// How a volume's voxels go to a GL texture: the internal format and the upload format and
// type; f32 volumes with non-finite voxels become RG32F (value, validity) texels of 8 bytes.
// f32 voxels are normalised to the value range in double on the way (unless that range is
// [0, 1]); integer voxels go up as they are.
struct TexelLayout {
  GLenum internalFormat;
  GLenum format;
  GLenum type;
  std::size_t texelBytes;
  bool invalidVoxels;
  bool normalised = false;  // written by writeTexel, not copied
  bool widened = false;     // u8 voxels as R16 (v * 257), for exact filtering
};
// `widenU8`: 8-bit voxels go up as 16-bit texels, which drivers that filter 16-bit textures in
// float (filtersExactly) interpolate exactly; 8-bit textures they filter in 8-bit fixed point.
TexelLayout texelLayout(const Volume& volume, bool widenU8 = false);

// True when this context's linear filtering of 16-bit UNORM 3D textures is exact to float
// precision (llvmpipe: float weights), so the ray casters' full-precision sampling can use
// texture() instead of eight texelFetch. GPUs filter with 8-bit fractional weights and fail.
// Probed once per context: a two-texel texture sampled at fractions no 8-bit weight gives.
bool filtersExactly(const Context& ctx);

// The most iterations one shader loop runs per invocation on this context, or 0 for no limit
// found (up to 2^20): llvmpipe ends any loop after 65535 iterations (counted over the whole
// invocation, not per entry into the loop), which cuts rays of more samples short silently.
// Probed once per context.
int loopIterationLimit(const Context& ctx);
// Writes voxel `index` of `volume`, whose voxel array is `voxels` (its data(), or its
// residentData() where that voxel is resident), as one texel of `layout` to `dst`.
void writeTexel(const Volume& volume, const std::byte* voxels, const TexelLayout& layout,
                std::size_t index, std::byte* dst);

// Throws a Backend-kind voxflow::Error when the volume exceeds the 3D texture limit.
// `widenU8` as for texelLayout; a cached texture of the other layout is replaced.
// A colour volume's colour (Volume::colour) as an RGBA8 3D texture with linear filtering, cached
// on the volume per context.
struct ColourTexture {
  std::shared_ptr<Texture> texture;
  std::uint64_t context = 0;
};
std::shared_ptr<const ColourTexture> colourTexture(const Volume& volume, const Context& ctx);

std::shared_ptr<const VolumeTexture> volumeTexture(const Volume& volume, const Context& ctx,
                                                   bool widenU8 = false);

// The central differences of a volume's normalised values at every voxel (x, y, z: the next
// voxel's value minus the previous one's, the border voxels standing in for those beyond), as
// an RGBA16F 3D texture with linear filtering, cached on the volume per context. Interpolated
// trilinearly they equal the central differences of the trilinearly interpolated field one
// voxel either side, as the ray casters' on-the-fly gradients take them, inside the outer half
// voxel (glsl/lib/shading.glsl scales that shell); half floats hold each to 2^-11 of itself.
// One fetch per shaded sample instead of six (docs/performance.md). f32 volumes with invalid
// voxels have none (throws).
struct GradientTexture {
  std::shared_ptr<Texture> texture;
  std::uint64_t context = 0;
};
std::shared_ptr<const GradientTexture> gradientTexture(const Volume& volume, const Context& ctx);
// One texel of the gradient texture (RGBA16F: the central differences of `voxel`, its
// neighbours clamped to the volume, over the value range's width; A zero), read from the
// volume's resident voxels: voxel and its six neighbours must be resident. The brick pool's
// gradient slots hold the same texels.
void writeGradientTexel(const Volume& volume, glm::ivec3 voxel, std::uint16_t* dst);

// Texture-value to normalised-value map for `volume` (exposed for tests and other renderers).
glm::dvec2 normalisedValueMap(const Volume& volume);

}  // namespace voxflow::gl
