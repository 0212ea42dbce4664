#pragma once
// The shared half of the entry/exit-point processors: given glsl/entry_exit_points.comp with its
// camera (or per-view cameras) already set, intersects `volume`'s box for every pixel of `size`
// and returns the two RGBA32F images, both carrying `layout` (which views made which pixels).
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow::gl {

struct EntryExitImages {
  std::shared_ptr<Image> entry;
  std::shared_ptr<Image> exit;
};

// The last images an entry/exit-point processor made and what made them. A new volume with the
// same box in the world (a frame of a sequence) seen by the same views gives the same images, so
// they are published again instead of recomputed.
class EntryExitCache {
 public:
  // The cached images when they were made on `ctx` for `volume`'s box and `layout`; else null.
  const EntryExitImages* find(const Volume& volume, const ViewLayout& layout,
                              const Context& ctx) const;
  void store(const Volume& volume, const ViewLayout& layout, const Context& ctx,
             EntryExitImages images);

 private:
  std::uint64_t context_ = 0;  // the context's identity
  glm::dmat4 textureToWorld_{0.0};
  ViewLayout layout_;
  EntryExitImages images_;
};

// The views of an image this process computes rays for: view v where v % ranks == rank (a
// view-parallel run, docs/distributed.md); the others miss the volume. The program must then be
// compiled with VIEW_SUBSET.
struct ViewShare {
  int rank = 0;
  int ranks = 1;
  bool all() const { return ranks <= 1; }
};

EntryExitImages dispatchEntryExitPoints(const Program& program, const Volume& volume,
                                        glm::ivec2 size, std::shared_ptr<const ViewLayout> layout,
                                        ViewShare share = {});

}  // namespace voxflow::gl
