#pragma once
// The shared half of the entry/exit-point processors: given glsl/entry_exit_points.comp with its
// camera (or per-view cameras) already set, intersects `volume`'s box for every pixel of `size`
// and returns the two RGBA32F images, both carrying `layout` (which views made which pixels).
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow::gl {

struct EntryExitImages {
  std::shared_ptr<Image> entry;
  std::shared_ptr<Image> exit;
};

EntryExitImages dispatchEntryExitPoints(const Program& program, const Volume& volume,
                                        glm::ivec2 size, std::shared_ptr<const ViewLayout> layout);

}  // namespace voxflow::gl
