#pragma once
// An RGBA image, optionally with depth (docs/conventions.md §2). Colour is linear, premultiplied RGBA;
// rows are stored bottom-up (OpenGL order). An image rendered on the GPU keeps its pixels there
// until a consumer asks for them on the CPU.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/representations.hpp"
#include "voxflow/core/view_layout.hpp"

namespace voxflow {

// Storage precision. RGBA8 images hold values quantised to k/255 (on the GPU: GL_RGBA8);
// the CPU side is float for both, so consumers need one code path.
enum class PixelFormat { RGBA8, RGBA32F };
std::string toString(PixelFormat f);

class Image {
 public:
  Image(glm::ivec2 size, PixelFormat format);

  glm::ivec2 size() const { return size_; }
  PixelFormat format() const { return format_; }
  std::size_t pixelCount() const { return static_cast<std::size_t>(size_.x) * size_.y; }

  // 4 floats per pixel. Fetched from the GPU on first call when the image lives there.
  const std::vector<float>& color() const;
  // Takes 4 floats per pixel; an RGBA8 image clamps to [0,1] and rounds to k/255.
  void setColor(std::vector<float> rgba);
  bool hasDepth() const { return hasDepth_; }
  const std::vector<float>& depth() const;
  void setDepth(std::vector<float> depth);

  // Makes the CPU pixels come from `fetchColor` (and `fetchDepth`, if given) when first asked.
  void setDeferredPixels(std::function<std::vector<float>()> fetchColor,
                         std::function<std::vector<float>()> fetchDepth = {});

  glm::vec4 pixel(int x, int y) const;

  const RepresentationCache& representations() const { return reps_; }

  // The views the image holds, when its producer says (entry/exit points do); null otherwise.
  const std::shared_ptr<const ViewLayout>& viewLayout() const { return layout_; }
  void setViewLayout(std::shared_ptr<const ViewLayout> layout) { layout_ = std::move(layout); }

 private:
  glm::ivec2 size_;
  PixelFormat format_;
  bool hasDepth_ = false;
  mutable std::vector<float> color_;
  mutable std::vector<float> depth_;
  mutable std::function<std::vector<float>()> fetchColor_;
  mutable std::function<std::vector<float>()> fetchDepth_;
  RepresentationCache reps_;
  std::shared_ptr<const ViewLayout> layout_;
};

}  // namespace voxflow
