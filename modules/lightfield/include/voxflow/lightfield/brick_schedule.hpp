#pragma once
// CPU scheduling of the brick-based light-field ray caster (thesis §5.3, steps 2 and 3): one
// overall brick order, per-view front-to-back render lists with screen bounds (Algorithm 1 per
// view, in parallel), and per-view sub-buffers that bricks may share (Algorithm 2's purpose,
// with a rule that provably keeps the compositing order; docs/design-decisions.md).
//
// Orders are decided in brick-grid space, where every brick is a unit cube. A ray leaving brick
// A for its face neighbour B crosses their common face plane, so the eye is on A's side: A is
// nearer the eye along that axis. Every ray crosses a chain of face neighbours, so any order in
// which each brick follows its nearer face neighbours is a visibility order, for any eye
// position, inside the volume too. An affine map (texture to world) keeps straight lines
// straight, so this holds in world space. The overall render order sorts bricks by distance
// from the camera plane's centre (for the centre eye itself a visibility order: the grid is the
// Voronoi diagram of the brick centres).
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/view_layout.hpp"
#include "voxflow/ess/brick_info.hpp"

namespace voxflow::lightfield {

// Pixel bounds [lo, hi) inside one view's tile.
struct PixelRect {
  glm::ivec2 lo{0};
  glm::ivec2 hi{0};
  bool empty() const { return hi.x <= lo.x || hi.y <= lo.y; }
  bool overlaps(const PixelRect& o) const {
    return lo.x < o.hi.x && o.lo.x < hi.x && lo.y < o.hi.y && o.lo.y < hi.y;
  }
  void grow(const PixelRect& o) {
    lo = glm::min(lo, o.lo);
    hi = glm::max(hi, o.hi);
  }
};

// A run of a view's render list that shares one buffer: entries [first, first + count).
struct SubBuffer {
  PixelRect rect;  // covers every member's projection
  std::uint32_t first = 0;
  std::uint32_t count = 0;
};

// How the GPU passes order a frame's jobs (a job: one brick in one view it shows in).
enum class PassOrder {
  // Each job follows the jobs before it in its own view's front-to-back list that write the same
  // sub-buffer pixels: a brick's views may fall in different passes, and any run of a view's
  // list may share a sub-buffer, so memory alone limits sharing (one buffer per view wherever
  // its bricks' bounding rectangle takes no more pixels than their projections).
  View,
  // A brick's views share one pass (the thesis's brick-major order: a brick is read once for all
  // views): then a sub-buffer's bricks must also follow the overall render order.
  Brick,
};

struct ViewSchedule {
  std::vector<std::uint32_t> bricks;  // brick indices, front to back for this view
  std::vector<PixelRect> rects;       // each brick's projection (conservative), same order
  std::vector<SubBuffer> subBuffers;  // in compositing order (front to back)
};

struct BrickSchedule {
  PassOrder order = PassOrder::Brick;  // what the sub-buffers were made for
  // Active bricks in the order the GPU renders them: by distance from the camera plane's
  // centre (the mean eye), nearest first.
  std::vector<std::uint32_t> renderOrder;
  std::vector<std::uint32_t> renderIndex;  // per brick: its place in renderOrder (or ~0u)
  std::vector<ViewSchedule> views;
  std::size_t subBufferCount() const;
  std::size_t listedBricks() const;  // sum over views of bricks on screen
  std::size_t subBufferPixels() const;
};

// Conservative projection of brick `brick` into view v of `layout`: the pixel centres whose rays
// can cross the brick's box (their ray's float rounding allowed for); the whole tile when the box
// reaches behind the eye's near plane; empty when off screen.
PixelRect projectBrick(const ess::BrickStatistics& grid, std::size_t brick,
                       const glm::dmat4& textureToWorld, const ViewLayout& layout, int view);

// Scheduling for all views of `layout` (parallel over views), for passes in `order`. Only bricks
// flagged in `active` are listed; bricks off screen in a view are left out of its list. A brick
// joins a sub-buffer only while the grown buffer stays within `maxGrowth` times the sum of its
// members' projection areas (what they would take one buffer per brick): 1 keeps the atlas
// within one buffer per brick projection, infinity joins whenever the order allows (fewest
// sub-buffers). For PassOrder::View a view's whole list shares one buffer when that stays within
// the limit.
BrickSchedule scheduleBricks(const ess::BrickStatistics& grid,
                             const std::vector<std::uint8_t>& active,
                             const glm::dmat4& textureToWorld, const ViewLayout& layout,
                             double maxGrowth, PassOrder order);

// The GPU passes of a schedule: one dispatch per pass renders all of that pass's jobs. A job's
// pass comes after the pass of every job it must follow (PassOrder) whose projection overlaps its
// own in a sub-buffer they share (overlap tested on cells of `cell` x `cell` pixels of the
// sub-buffer: conservative). So the jobs of one pass never write the same sub-buffer pixel, every
// pixel still receives its bricks front to back, and the image is the brick-by-brick one; only
// the number of dispatches (and GPU synchronisations) falls, from one per brick to about the
// most bricks one pixel sees. For PassOrder::Brick a brick's jobs share its pass.
struct PassPlan {
  std::vector<std::vector<std::uint32_t>> passOf;  // per view, per list entry (ViewSchedule)
  std::uint32_t passes = 0;
};
PassPlan planPasses(const BrickSchedule& schedule, int cell);
// The thesis's loop: one pass per brick, in render order (PassOrder::Brick schedules only).
PassPlan onePassPerBrick(const BrickSchedule& schedule);

}  // namespace voxflow::lightfield
