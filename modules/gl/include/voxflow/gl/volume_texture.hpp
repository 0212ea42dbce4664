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
  std::weak_ptr<ContextToken> token;
};

// How a volume's voxels go to a GL texture: the internal format and the upload format and
// type; f32 volumes with non-finite voxels become RG32F (value, validity) texels of 8 bytes.
struct TexelLayout {
  GLenum internalFormat;
  GLenum format;
  GLenum type;
  std::size_t texelBytes;
  bool invalidVoxels;
};
TexelLayout texelLayout(const Volume& volume);
// Writes voxel `index` of `volume` as one texel of `layout` to `dst`.
void writeTexel(const Volume& volume, const TexelLayout& layout, std::size_t index, std::byte* dst);

// Throws a Backend-kind voxflow::Error when the volume exceeds the 3D texture limit.
std::shared_ptr<const VolumeTexture> volumeTexture(const Volume& volume, const Context& ctx);

// Texture-value to normalised-value map for `volume` (exposed for tests and other renderers).
glm::dvec2 normalisedValueMap(const Volume& volume);

}  // namespace voxflow::gl
