#include "voxflow/core/image.hpp"

#include <algorithm>
#include <cmath>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow {

Image::Image(glm::ivec2 size, PixelFormat format) : size_(size), format_(format) {
  if (size.x <= 0 || size.y <= 0 || size.x > 65536 || size.y > 65536) {
    throw Error("image size must be within 1..65536 on each side, got " + std::to_string(size.x) +
                " x " + std::to_string(size.y));
  }
  requireMemory(pixelCount() * 4 * sizeof(float),
                "a " + std::to_string(size.x) + " x " + std::to_string(size.y) + " image");
  color_.assign(pixelCount() * 4, 0.0f);
}

const std::vector<float>& Image::color() const {
  if (fetchColor_) {
    color_ = fetchColor_();
    fetchColor_ = {};
  }
  return color_;
}

std::string toString(PixelFormat f) {
  return f == PixelFormat::RGBA8 ? "rgba8" : "rgba32f";
}

void Image::setColor(std::vector<float> rgba) {
  if (rgba.size() != pixelCount() * 4) throw Error("image colour buffer has the wrong size");
  if (format_ == PixelFormat::RGBA8) {
    for (float& v : rgba) v = std::round(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f;
  }
  color_ = std::move(rgba);
  fetchColor_ = {};
}

const std::vector<float>& Image::depth() const {
  if (!hasDepth_) throw Error("image has no depth");
  if (fetchDepth_) {
    depth_ = fetchDepth_();
    fetchDepth_ = {};
  }
  return depth_;
}

void Image::setDepth(std::vector<float> depth) {
  if (depth.size() != pixelCount()) throw Error("image depth buffer has the wrong size");
  depth_ = std::move(depth);
  hasDepth_ = true;
  fetchDepth_ = {};
}

void Image::setDeferredPixels(std::function<std::vector<float>()> fetchColor,
                              std::function<std::vector<float>()> fetchDepth) {
  fetchColor_ = std::move(fetchColor);
  if (fetchDepth) {
    hasDepth_ = true;
    fetchDepth_ = std::move(fetchDepth);
  }
}

glm::vec4 Image::pixel(int x, int y) const {
  const auto& c = color();
  const std::size_t i = (static_cast<std::size_t>(y) * size_.x + x) * 4;
  return {c[i], c[i + 1], c[i + 2], c[i + 3]};
}

}  // namespace voxflow
