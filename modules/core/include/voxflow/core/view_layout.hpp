#pragma once
// How an image holds several views (docs/conventions.md §5): a quilt of cols x rows tiles of one
// size, tile (col, row) holding view row * cols + col, row 0 at the bottom; and the camera of each
// view. Entry/exit-point processors attach it to their images, so ray casters and the reference
// renderer know which camera each pixel belongs to. A single view is a 1x1 layout.
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/camera.hpp"

namespace voxflow {

struct ViewLayout {
  glm::ivec2 tiles{1, 1};
  glm::ivec2 tileSize{1, 1};
  std::vector<Camera> cameras;  // tiles.x * tiles.y, in view order
  // Width / height of each view as rendered, when it is not the tile's: a Looking Glass quilt
  // holds 16:9 views squeezed into square tiles (its file name's `a{aspect}`). 0: the tile's.
  double viewAspect = 0.0;

  int viewCount() const { return tiles.x * tiles.y; }
  glm::ivec2 imageSize() const { return tiles * tileSize; }
  glm::ivec2 tileOrigin(int v) const {
    return {(v % tiles.x) * tileSize.x, (v / tiles.x) * tileSize.y};
  }
  int viewAt(glm::ivec2 pixel) const {
    const glm::ivec2 t = pixel / tileSize;
    return t.y * tiles.x + t.x;
  }
  // The views' aspect: what their cameras project with and the quilt's name says.
  double aspect() const {
    return viewAspect > 0.0 ? viewAspect : static_cast<double>(tileSize.x) / tileSize.y;
  }
  bool operator==(const ViewLayout&) const = default;
};

}  // namespace voxflow
