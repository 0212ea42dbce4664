#include "voxflow/gl/image_texture.hpp"

namespace voxflow::gl {

std::shared_ptr<Image> imageFromTexture(std::shared_ptr<Texture> color, PixelFormat format) {
  auto image = std::make_shared<Image>(glm::ivec2(color->size()), format);
  image->setDeferredPixels([color] {
    std::vector<float> px;
    color->download(GL_RGBA, GL_FLOAT, px);
    return px;
  });
  auto rep = std::make_shared<ImageTexture>();
  rep->color = std::move(color);
  image->representations().set<ImageTexture>(rep);
  return image;
}

std::shared_ptr<Texture> imageTexture(const Image& image) {
  if (auto rep = image.representations().get<ImageTexture>()) return rep->color;
  // An 8-bit image stays 8-bit on the GPU: a quarter of the memory and of the traffic.
  const GLenum internal = image.format() == PixelFormat::RGBA8 ? GL_RGBA8 : GL_RGBA32F;
  auto tex =
      std::make_shared<Texture>(GL_TEXTURE_2D, internal, glm::ivec3(image.size(), 1), GL_LINEAR);
  tex->upload(GL_RGBA, GL_FLOAT, image.color().data());
  auto rep = std::make_shared<ImageTexture>();
  rep->color = tex;
  image.representations().set<ImageTexture>(rep);
  return tex;
}

}  // namespace voxflow::gl
