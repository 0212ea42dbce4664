#include "voxflow/gl/volume_texture.hpp"

#include <cmath>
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
  GLenum internal = GL_R8, type = GL_UNSIGNED_BYTE;
  switch (volume.format()) {
    case VoxelFormat::U8:
      internal = GL_R8;
      type = GL_UNSIGNED_BYTE;
      break;
    case VoxelFormat::U16:
      internal = GL_R16;
      type = GL_UNSIGNED_SHORT;
      break;
    case VoxelFormat::I16:
      internal = GL_R16_SNORM;
      type = GL_SHORT;
      break;
    case VoxelFormat::F32:
      internal = GL_R32F;
      type = GL_FLOAT;
      break;
  }
  auto rep = std::make_shared<VolumeTexture>();
  if (volume.format() == VoxelFormat::F32 && volume.nonFiniteCount() > 0) {
    std::vector<float> rg(volume.voxelCount() * 2);
    const auto* f = reinterpret_cast<const float*>(volume.data());
    for (std::size_t i = 0; i < volume.voxelCount(); ++i) {
      const bool valid = std::isfinite(f[i]);
      rg[2 * i] = valid ? f[i] : 0.0f;
      rg[2 * i + 1] = valid ? 1.0f : 0.0f;
    }
    rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, GL_RG32F, d, GL_LINEAR);
    rep->texture->upload(GL_RG, GL_FLOAT, rg.data());
    rep->hasInvalidVoxels = true;
  } else {
    rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, internal, d, GL_LINEAR);
    rep->texture->upload(GL_RED, type, volume.data());
  }
  rep->valueMap = glm::vec2(normalisedValueMap(volume));
  rep->token = ctx.token();
  volume.representations().set<VolumeTexture>(rep);
  return rep;
}

}  // namespace voxflow::gl
