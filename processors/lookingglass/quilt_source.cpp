#include "lookingglass/quilt_source.hpp"

#include <optional>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/view_layout.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/lookingglass/calibration.hpp"

namespace voxflow {

const ProcessorInfo& QuiltSource::processorInfo() {
  static const ProcessorInfo info{
      "QuiltSource",
      "Quilt Source",
      "sources",
      "Reads a quilt image (PNG, EXR, TIFF, ...) for the Looking Glass swizzler. Its tiles come "
      "from the file name's _qs{cols}x{rows}a{aspect} part (for example "
      "'scene_qs8x6a0.75.png'), or from 'tiles' when set, which wins. Tiles are "
      "floor(width / cols) x floor(height / rows) pixels, view 0 at the bottom left; leftover "
      "pixels on the right and top are padding. The views' aspect is the name's {aspect} "
      "(a standard 16-inch gen3 quilt, _qs7x7a1.77778, holds 16:9 views in square tiles), "
      "else the tiles'; the swizzler's quiltAspect overrides both.",
      false,
      false};
  return info;
}

QuiltSource::QuiltSource()
    : file("file", "File", FilePathProperty::Mode::Input, {}, "The quilt image."),
      tiles("tiles", "Tiles", glm::ivec2(0), glm::ivec2(0), glm::ivec2(256),
            "Columns and rows; [0, 0]: from the file name.") {
  addPort(quilt);
  addProperty(file);
  addProperty(tiles);
}

void QuiltSource::provide(std::shared_ptr<const Image> image) {
  provided_ = std::move(image);
  invalidate(InvalidationLevel::Output);
}

void QuiltSource::process(EvaluationContext&) {
  std::shared_ptr<Image> img;
  std::optional<lookingglass::QuiltName> named;
  if (provided_) {
    if (!file.get().empty()) {
      throw Error("a quilt was given in code and 'file' is set too; clear one of them",
                  file.errorContext());
    }
    // The layout below goes on a copy.
    img = std::make_shared<Image>(provided_->size(), provided_->format());
    img->setColor(provided_->color());
  } else {
    if (file.get().empty()) throw Error("no quilt file is set", file.errorContext());
    try {
      img = io::readImage(file.path());
    } catch (const Error& e) {
      throw e.nestedIn(file.errorContext());
    }
    named = lookingglass::parseQuiltName(file.path().filename().string());
  }
  glm::ivec2 t = tiles.get();
  if (t.x == 0 && t.y == 0) {
    if (!named) {
      throw Error(provided_ ? std::string("the quilt given in code needs 'tiles' set")
                            : "the file name has no _qs{cols}x{rows}a{aspect} part; set 'tiles'",
                  file.errorContext());
    }
    t = {named->cols, named->rows};
  }
  if (t.x < 1 || t.y < 1) throw Error("tiles must be at least 1 x 1", tiles.errorContext());
  auto layout = std::make_shared<ViewLayout>();
  layout->tiles = t;
  layout->tileSize = img->size() / t;
  // The name's a{aspect} is the views' aspect (a 16:9 view in a square tile, say); without a
  // name, the tiles' own.
  if (named) layout->viewAspect = named->aspect;
  if (layout->tileSize.x < 1 || layout->tileSize.y < 1) {
    throw Error("a " + std::to_string(img->size().x) + " x " + std::to_string(img->size().y) +
                    " image cannot hold " + std::to_string(t.x) + " x " + std::to_string(t.y) +
                    " tiles",
                file.errorContext());
  }
  img->setViewLayout(layout);
  quilt.setData(img);
}

}  // namespace voxflow
