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
  std::weak_ptr<ContextToken> token;
};

// Throws a Backend-kind voxflow::Error when the volume exceeds the 3D texture limit.
std::shared_ptr<const VolumeTexture> volumeTexture(const Volume& volume, const Context& ctx);

// Texture-value to normalised-value map for `volume` (exposed for tests and other renderers).
glm::dvec2 normalisedValueMap(const Volume& volume);

}  // namespace voxflow::gl
