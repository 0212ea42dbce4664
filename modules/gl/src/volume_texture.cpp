#include "voxflow/gl/volume_texture.hpp"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"

namespace voxflow::gl {

glm::dvec2 normalisedValueMap(const Volume& volume) {
  // Texel value -> data value, per upload format (UNORM/SNORM normalise on sampling).
  const double scale = fullScaleValue(volume.format());
  const ValueRange r = volume.valueRange();
  const double width = r.max > r.min ? r.max - r.min : 1.0;
  return {scale / width, -r.min / width};
}

TexelLayout texelLayout(const Volume& volume) {
  switch (volume.format()) {
    case VoxelFormat::U8:
      return {GL_R8, GL_RED, GL_UNSIGNED_BYTE, 1, false};
    case VoxelFormat::U16:
      return {GL_R16, GL_RED, GL_UNSIGNED_SHORT, 2, false};
    case VoxelFormat::I16:
      return {GL_R16_SNORM, GL_RED, GL_SHORT, 2, false};
    case VoxelFormat::F32:
      break;
  }
  if (volume.nonFiniteCount() > 0) return {GL_RG32F, GL_RG, GL_FLOAT, 8, true};
  return {GL_R32F, GL_RED, GL_FLOAT, 4, false};
}

void writeTexel(const Volume& volume, const TexelLayout& layout, std::size_t index,
                std::byte* dst) {
  const std::size_t raw = bytesPerVoxel(volume.format());
  if (!layout.invalidVoxels) {
    std::memcpy(dst, volume.data() + index * raw, raw);
    return;
  }
  float f;
  std::memcpy(&f, volume.data() + index * 4, 4);
  const bool valid = std::isfinite(f);
  const float rg[2] = {valid ? f : 0.0f, valid ? 1.0f : 0.0f};
  std::memcpy(dst, rg, 8);
}

std::shared_ptr<const VolumeTexture> volumeTexture(const Volume& volume, const Context& ctx) {
  if (auto rep = volume.representations().get<VolumeTexture>();
      rep && !rep->token.expired() && rep->token.lock() == ctx.token().lock()) {
    return rep;
  }
  const glm::ivec3 d = volume.dimensions();
  const int limit = ctx.max3DTextureSize();
  if (d.x > limit || d.y > limit || d.z > limit) {
    throw Error("volume of " + std::to_string(d.x) + " x " + std::to_string(d.y) + " x " +
                    std::to_string(d.z) + " voxels exceeds this GL's 3D texture limit of " +
                    std::to_string(limit) + " per side",
                {}, ErrorKind::Backend);
  }
  const TexelLayout layout = texelLayout(volume);
  auto rep = std::make_shared<VolumeTexture>();
  rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, layout.internalFormat, d, GL_LINEAR);
  if (layout.invalidVoxels) {
    std::vector<std::byte> texels(volume.voxelCount() * layout.texelBytes);
    for (std::size_t i = 0; i < volume.voxelCount(); ++i) {
      writeTexel(volume, layout, i, texels.data() + i * layout.texelBytes);
    }
    rep->texture->upload(layout.format, layout.type, texels.data());
  } else {
    rep->texture->upload(layout.format, layout.type, volume.data());  // no copy
  }
  rep->hasInvalidVoxels = layout.invalidVoxels;
  rep->valueMap = glm::vec2(normalisedValueMap(volume));
  rep->token = ctx.token();
  volume.representations().set<VolumeTexture>(rep);
  return rep;
}

}  // namespace voxflow::gl
