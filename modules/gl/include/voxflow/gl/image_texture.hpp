#pragma once
// Images that live on the GPU: an RGBA32F texture, read back only when a consumer asks.
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow::gl {

struct ImageTexture {
  std::shared_ptr<Texture> color;
};

// Wraps `color` (a 2D GL_RGBA32F or GL_RGBA8 texture) as an Image of `format`; its CPU pixels
// are downloaded (as float) on first use.
std::shared_ptr<Image> imageFromTexture(std::shared_ptr<Texture> color, PixelFormat format);
// The GPU texture of `image` (GL_RGBA8 or GL_RGBA32F by its format), uploading its CPU pixels if
// it has none yet.
std::shared_ptr<Texture> imageTexture(const Image& image);

}  // namespace voxflow::gl
