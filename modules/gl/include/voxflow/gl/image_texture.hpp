#pragma once
// Images that live on the GPU: an RGBA32F texture, read back only when a consumer asks.
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow::gl {

struct ImageTexture {
  std::shared_ptr<Texture> color;
};

// Wraps `color` (GL_RGBA32F, 2D) as an Image; its CPU pixels are downloaded on first use.
std::shared_ptr<Image> imageFromTexture(std::shared_ptr<Texture> color, PixelFormat format);
// The RGBA32F texture of `image`, uploading its CPU pixels if it has none yet.
std::shared_ptr<Texture> imageTexture(const Image& image);

}  // namespace voxflow::gl
