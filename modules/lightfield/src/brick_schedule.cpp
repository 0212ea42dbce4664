#include "voxflow/lightfield/brick_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::lightfield {

std::size_t BrickSchedule::subBufferCount() const {
  std::size_t n = 0;
  for (const ViewSchedule& v : views) n += v.subBuffers.size();
  return n;
}

std::size_t BrickSchedule::listedBricks() const {
  std::size_t n = 0;
  for (const ViewSchedule& v : views) n += v.bricks.size();
  return n;
}

std::size_t BrickSchedule::subBufferPixels() const {
  std::size_t n = 0;
  for (const ViewSchedule& v : views) {
    for (const SubBuffer& s : v.subBuffers) {
      n += static_cast<std::size_t>(s.rect.hi.x - s.rect.lo.x) * (s.rect.hi.y - s.rect.lo.y);
    }
  }
  return n;
}

namespace {

// The brick's box in texture coordinates (clipped to the volume: partial far bricks).
void brickBox(const ess::BrickStatistics& g, std::size_t brick, glm::dvec3& lo, glm::dvec3& hi) {
  const glm::ivec3 b = g.coord(brick);
  const glm::dvec3 dims(g.volumeDims);
  lo = glm::dvec3(b * g.brickSize) / dims;
  hi = glm::dvec3(glm::min((b + 1) * g.brickSize, g.volumeDims)) / dims;
}

// World position to brick-grid coordinates (bricks are unit cubes there).
glm::dvec3 toGrid(const ess::BrickStatistics& g, const glm::dmat4& worldToTexture,
                  const glm::dvec3& world) {
  return glm::dvec3(worldToTexture * glm::dvec4(world, 1.0)) * glm::dvec3(g.volumeDims) /
         static_cast<double>(g.brickSize);
}

std::size_t area(const PixelRect& r) {
  return r.empty() ? 0 : static_cast<std::size_t>(r.hi.x - r.lo.x) * (r.hi.y - r.lo.y);
}

double gridDistance2(const ess::BrickStatistics& g, std::size_t brick, const glm::dvec3& eye) {
  // (Used for the overall order; per-view lists come from the grid's visibility relation.)
  const glm::dvec3 c = glm::dvec3(g.coord(brick)) + 0.5;
  const glm::dvec3 d = c - eye;
  return glm::dot(d, d);
}

}  // namespace

// How far outside a brick's projected bounds (in pixels) a pixel centre may lie and still be
// ray cast for it. The projection here is in double; the ray a pixel casts runs between entry
// and exit points stored in float, and a sample belongs to the brick its float position falls
// in: both differ from the exact ray by about 1e-5 pixels on the tiles here, so 0.01 leaves
// three orders of magnitude.
constexpr double kCentreMargin = 0.01;

namespace {
// projectBrick for one view: the texture-to-clip matrix made once, not per brick and corner.
class BrickProjector {
 public:
  BrickProjector(const ess::BrickStatistics& grid, const glm::dmat4& textureToWorld,
                 const ViewLayout& layout, int view)
      : grid_(grid), tile_(layout.tileSize) {
    const Camera& cam = layout.cameras[static_cast<std::size_t>(view)];
    toView_ = cam.viewMatrix() * textureToWorld;
    toClip_ = cam.projectionMatrix(layout.aspect()) * toView_;
    perspective_ = cam.projection == Projection::Perspective;
    nearPlane_ = cam.nearPlane;
  }

  PixelRect operator()(std::size_t brick) const {
    const PixelRect whole{glm::ivec2(0), tile_};
    glm::dvec3 lo, hi;
    brickBox(grid_, brick, lo, hi);
    glm::dvec2 pmin(std::numeric_limits<double>::max());
    glm::dvec2 pmax(-std::numeric_limits<double>::max());
    for (int k = 0; k < 8; ++k) {
      const glm::dvec4 t((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z, 1.0);
      if (perspective_ && -(toView_ * t).z <= nearPlane_) {
        return whole;  // reaches behind the near plane: the projection is unbounded
      }
      const glm::dvec4 clip = toClip_ * t;
      const glm::dvec2 ndc = glm::dvec2(clip) / clip.w;
      // Pixel-centre coordinates: pixel x's ray passes through ndc (x + 0.5) / w * 2 - 1.
      const glm::dvec2 p = (ndc + 1.0) * 0.5 * glm::dvec2(tile_) - 0.5;
      pmin = glm::min(pmin, p);
      pmax = glm::max(pmax, p);
    }
    // Pixels whose centres lie within the projected hull's bounds (each pixel casts the one ray
    // through its centre: MultiViewEntryExitPoints), widened by kCentreMargin for rounding;
    // clipped to the tile. At many views a brick covers a few pixels of a view, and a margin of
    // a whole pixel or two on each side had made the passes ray cast several times the pixels
    // the bricks cover (docs/performance.md, "Light-field jobs of the pixels a brick covers").
    const glm::dvec2 lo2 = glm::ceil(pmin - kCentreMargin),
                     hi2 = glm::floor(pmax + kCentreMargin) + 1.0;
    PixelRect r;
    r.lo = glm::ivec2(glm::clamp(lo2, glm::dvec2(0.0), glm::dvec2(tile_)));
    r.hi = glm::ivec2(glm::clamp(hi2, glm::dvec2(0.0), glm::dvec2(tile_)));
    if (r.empty()) return PixelRect{};
    return r;
  }

 private:
  const ess::BrickStatistics& grid_;
  glm::ivec2 tile_;
  glm::dmat4 toView_{1.0}, toClip_{1.0};
  bool perspective_ = true;
  double nearPlane_ = 0.0;
};
}  // namespace

PixelRect projectBrick(const ess::BrickStatistics& grid, std::size_t brick,
                       const glm::dmat4& textureToWorld, const ViewLayout& layout, int view) {
  return BrickProjector(grid, textureToWorld, layout, view)(brick);
}

BrickSchedule scheduleBricks(const ess::BrickStatistics& grid,
                             const std::vector<std::uint8_t>& active,
                             const glm::dmat4& textureToWorld, const ViewLayout& layout,
                             double maxGrowth, PassOrder order) {
  if (!(maxGrowth >= 1.0)) {
    throw Error("scheduleBricks: the sub-buffer growth limit must be at least 1, got " +
                std::to_string(maxGrowth));
  }
  if (active.size() != grid.brickCount()) {
    throw Error("scheduleBricks: " + std::to_string(active.size()) + " flags for " +
                std::to_string(grid.brickCount()) + " bricks");
  }
  if (layout.cameras.size() != static_cast<std::size_t>(layout.viewCount())) {
    throw Error("scheduleBricks: the view layout has no camera per view");
  }
  const glm::dmat4 worldToTexture = glm::inverse(textureToWorld);
  BrickSchedule s;
  s.order = order;
  // The overall order: by distance from the camera plane's centre, the mean of the eyes.
  glm::dvec3 centre(0.0);
  for (const Camera& c : layout.cameras) centre += c.lookFrom;
  centre /= static_cast<double>(layout.cameras.size());
  const glm::dvec3 centreGrid = toGrid(grid, worldToTexture, centre);
  for (std::size_t i = 0; i < active.size(); ++i) {
    if (active[i]) s.renderOrder.push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<double> key(grid.brickCount(), 0.0);
  for (std::uint32_t b : s.renderOrder) key[b] = gridDistance2(grid, b, centreGrid);
  std::stable_sort(s.renderOrder.begin(), s.renderOrder.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  s.renderIndex.assign(grid.brickCount(), ~0u);
  for (std::size_t i = 0; i < s.renderOrder.size(); ++i) {
    s.renderIndex[s.renderOrder[i]] = static_cast<std::uint32_t>(i);
  }

  s.views.resize(static_cast<std::size_t>(layout.viewCount()));
  tbb::parallel_for(0, layout.viewCount(), [&](int v) {
    ViewSchedule& vs = s.views[static_cast<std::size_t>(v)];
    const glm::dvec3 eye =
        toGrid(grid, worldToTexture, layout.cameras[static_cast<std::size_t>(v)].lookFrom);
    // Render list: the on-screen active bricks in a front-to-back order for this eye that
    // follows the overall render order wherever visibility allows (so that sub-buffers can be
    // long runs). Visibility between face neighbours of the grid: the one nearer the eye along
    // their common axis comes first; any topological order of that relation over all bricks
    // (inactive and off-screen ones pass through) is a visibility order. Kahn's algorithm with
    // the ready bricks taken by overall render index gives the one closest to renderOrder.
    const BrickProjector project(grid, textureToWorld, layout, v);
    if (order == PassOrder::View) {
      // No sub-buffer needs the overall order here, so the list is simply the on-screen bricks
      // by their centres' distance from the eye in grid space (for an orthographic view, along
      // its direction). The grid is the Voronoi diagram of the brick centres: a ray that leaves
      // brick A for B crosses their bisector plane away from the eye, so A's centre is strictly
      // nearer (for rays from one eye, or along one direction). Partial far bricks are parts of
      // their cells. Sorting n bricks replaces Kahn's walk over every brick of the grid.
      const Camera& cam = layout.cameras[static_cast<std::size_t>(v)];
      const bool ortho = cam.projection == Projection::Orthographic;
      const glm::dvec3 dir =
          toGrid(grid, worldToTexture, cam.lookFrom + glm::normalize(cam.lookTo - cam.lookFrom)) -
          eye;
      struct Listed {
        double key;
        std::uint32_t brick;
        PixelRect rect;
      };
      std::vector<Listed> listed;
      for (std::uint32_t b : s.renderOrder) {
        const PixelRect r = project(b);
        if (r.empty()) continue;
        const glm::dvec3 c = glm::dvec3(grid.coord(b)) + 0.5;
        listed.push_back({ortho ? glm::dot(c, dir) : glm::dot(c - eye, c - eye), b, r});
      }
      std::sort(listed.begin(), listed.end(), [](const Listed& a, const Listed& b) {
        return a.key < b.key || (a.key == b.key && a.brick < b.brick);
      });
      for (const Listed& l : listed) {
        vs.bricks.push_back(l.brick);
        vs.rects.push_back(l.rect);
      }
    } else {
      const glm::ivec3 gd = grid.gridDims;
      const std::size_t n = grid.brickCount();
      std::vector<PixelRect> rect(n);
      std::vector<std::uint8_t> listedHere(n, 0);
      for (std::uint32_t b : s.renderOrder) {
        rect[b] = project(b);
        listedHere[b] = !rect[b].empty();
      }
      auto axisDistance = [&](int c, int k) { return std::abs(c + 0.5 - eye[k]); };
      std::vector<std::uint8_t> waiting(n, 0);  // predecessors not yet emitted
      const std::size_t stride[3] = {1, static_cast<std::size_t>(gd.x),
                                     static_cast<std::size_t>(gd.x) * gd.y};
      for (std::size_t i = 0; i < n; ++i) {
        const glm::ivec3 c = grid.coord(i);
        for (int k = 0; k < 3; ++k) {
          for (int step : {-1, 1}) {
            const int nc = c[k] + step;
            if (nc >= 0 && nc < gd[k] && axisDistance(nc, k) < axisDistance(c[k], k)) ++waiting[i];
          }
        }
      }
      // Ready bricks: pass-through ones first (their order does not matter), then by render index.
      auto priority = [&](std::size_t i) -> std::int64_t {
        return listedHere[i] ? static_cast<std::int64_t>(s.renderIndex[i]) : -1;
      };
      auto later = [&](std::size_t a, std::size_t b) { return priority(a) > priority(b); };
      std::vector<std::size_t> heap;
      for (std::size_t i = 0; i < n; ++i) {
        if (waiting[i] == 0) heap.push_back(i);
      }
      std::make_heap(heap.begin(), heap.end(), later);
      while (!heap.empty()) {
        std::pop_heap(heap.begin(), heap.end(), later);
        const std::size_t i = heap.back();
        heap.pop_back();
        if (listedHere[i]) {
          vs.bricks.push_back(static_cast<std::uint32_t>(i));
          vs.rects.push_back(rect[i]);
        }
        const glm::ivec3 c = grid.coord(i);
        for (int k = 0; k < 3; ++k) {
          for (int step : {-1, 1}) {
            const int nc = c[k] + step;
            if (nc < 0 || nc >= gd[k] || !(axisDistance(nc, k) > axisDistance(c[k], k))) continue;
            const std::size_t j = step > 0 ? i + stride[k] : i - stride[k];
            if (--waiting[j] == 0) {
              heap.push_back(j);
              std::push_heap(heap.begin(), heap.end(), later);
            }
          }
        }
      }
    }
    // Sub-buffers: runs of the render list, composited in list order. Each job composites
    // behind what its sub-buffer already holds. Passes by view (PassOrder::View) take every
    // view's jobs in its list order, so any run keeps the order, and memory alone decides: the
    // whole list in one buffer when its bounding rectangle is within the limit (no compositing
    // of sub-buffers, and early termination as brute force's), else runs as below. Passes by
    // brick take bricks in renderOrder, so a brick may join the current run only if it comes
    // after, in renderOrder, every member whose projection it overlaps; then every pixel of the
    // run sees its bricks in this view's front-to-back order.
    if (order == PassOrder::View && !vs.bricks.empty()) {
      PixelRect bounds = vs.rects.front();
      std::size_t projections = 0;
      for (const PixelRect& r : vs.rects) {
        bounds.grow(r);
        projections += area(r);
      }
      if (static_cast<double>(area(bounds)) <= maxGrowth * static_cast<double>(projections)) {
        vs.subBuffers.push_back(SubBuffer{bounds, 0, static_cast<std::uint32_t>(vs.bricks.size())});
        return;
      }
    }
    std::uint32_t runMaxIndex = 0;
    std::size_t runProjections = 0;  // the run's members' projection areas, summed
    for (std::uint32_t i = 0; i < vs.bricks.size(); ++i) {
      const std::uint32_t ri = s.renderIndex[vs.bricks[i]];
      bool join = !vs.subBuffers.empty();
      if (join) {
        // Memory: join only while the grown buffer stays within maxGrowth times the buffers
        // its members would take one per brick (1: the atlas never exceeds one buffer per brick
        // projection, and every overlap saved so far pays for later growth).
        const SubBuffer& run = vs.subBuffers.back();
        PixelRect grown = run.rect;
        grown.grow(vs.rects[i]);
        join = static_cast<double>(area(grown)) <=
               maxGrowth * static_cast<double>(runProjections + area(vs.rects[i]));
      }
      if (join && order == PassOrder::Brick && ri < runMaxIndex) {
        const SubBuffer& run = vs.subBuffers.back();
        for (std::uint32_t m = run.first; m < run.first + run.count && join; ++m) {
          if (s.renderIndex[vs.bricks[m]] > ri && vs.rects[m].overlaps(vs.rects[i])) join = false;
        }
      }
      if (join) {
        SubBuffer& run = vs.subBuffers.back();
        ++run.count;
        run.rect.grow(vs.rects[i]);
        runMaxIndex = std::max(runMaxIndex, ri);
        runProjections += area(vs.rects[i]);
      } else {
        vs.subBuffers.push_back(SubBuffer{vs.rects[i], i, 1});
        runMaxIndex = ri;
        runProjections = area(vs.rects[i]);
      }
    }
  });
  return s;
}

PassPlan planPasses(const BrickSchedule& schedule, int cell) {
  if (cell < 1) throw Error("planPasses: the cell size must be at least 1");
  // Per sub-buffer a height map of cells holding 1 + the latest pass that wrote each cell (0:
  // none yet); a job takes the first pass after every height under its rectangle.
  const std::size_t viewCount = schedule.views.size();
  struct Maps {
    std::vector<std::size_t> offset;       // per sub-buffer, its first cell
    std::vector<std::uint32_t> subBuffer;  // per list entry
    std::vector<std::uint32_t> height;
  };
  auto mapsOf = [&](const ViewSchedule& vs) {
    Maps m;
    m.subBuffer.resize(vs.bricks.size());
    std::size_t cells = 0;
    for (std::uint32_t k = 0; k < vs.subBuffers.size(); ++k) {
      const SubBuffer& sb = vs.subBuffers[k];
      m.offset.push_back(cells);
      const glm::ivec2 size = (sb.rect.hi - sb.rect.lo + cell - 1) / cell;
      cells += static_cast<std::size_t>(size.x) * size.y;
      for (std::uint32_t i = sb.first; i < sb.first + sb.count; ++i) m.subBuffer[i] = k;
    }
    m.height.assign(cells, 0u);
    return m;
  };
  // Visits the cells of list entry i's rectangle in its sub-buffer's map.
  auto forCells = [cell](const ViewSchedule& vs, Maps& m, std::uint32_t i, auto&& f) {
    const std::uint32_t k = m.subBuffer[i];
    const PixelRect& sb = vs.subBuffers[k].rect;
    const PixelRect& r = vs.rects[i];
    const int width = (sb.hi.x - sb.lo.x + cell - 1) / cell;
    const glm::ivec2 c0 = (r.lo - sb.lo) / cell, c1 = (r.hi - 1 - sb.lo) / cell;
    for (int y = c0.y; y <= c1.y; ++y) {
      std::uint32_t* row = m.height.data() + m.offset[k] + static_cast<std::size_t>(y) * width;
      for (int x = c0.x; x <= c1.x; ++x) f(row[x]);
    }
  };
  PassPlan plan;
  plan.passOf.resize(viewCount);
  for (std::size_t v = 0; v < viewCount; ++v)
    plan.passOf[v].assign(schedule.views[v].bricks.size(), 0u);
  if (schedule.order == PassOrder::View) {
    // Views are independent: each job after the jobs before it in its view's list.
    std::vector<std::uint32_t> passes(viewCount, 0u);
    tbb::parallel_for(std::size_t{0}, viewCount, [&](std::size_t v) {
      const ViewSchedule& vs = schedule.views[v];
      Maps m = mapsOf(vs);
      for (std::uint32_t i = 0; i < vs.bricks.size(); ++i) {
        std::uint32_t pass = 0;
        forCells(vs, m, i, [&](std::uint32_t h) { pass = std::max(pass, h); });
        forCells(vs, m, i, [&](std::uint32_t& h) { h = pass + 1; });
        plan.passOf[v][i] = pass;
        passes[v] = std::max(passes[v], pass + 1);
      }
    });
    for (std::uint32_t p : passes) plan.passes = std::max(plan.passes, p);
    return plan;
  }
  // By brick: per brick (render index), where it is listed; bricks in render order, each in the
  // first pass after every height under its rectangles in all views.
  struct Listing {
    std::uint32_t view, index;
  };
  std::vector<std::vector<Listing>> listings(schedule.renderOrder.size());
  std::vector<Maps> maps;
  for (std::size_t v = 0; v < viewCount; ++v) {
    const ViewSchedule& vs = schedule.views[v];
    maps.push_back(mapsOf(vs));
    for (std::uint32_t i = 0; i < vs.bricks.size(); ++i) {
      const std::uint32_t order = schedule.renderIndex[vs.bricks[i]];
      if (order >= listings.size()) throw Error("planPasses: a listed brick has no render index");
      listings[order].push_back({static_cast<std::uint32_t>(v), i});
    }
  }
  for (std::size_t o = 0; o < listings.size(); ++o) {
    std::uint32_t pass = 0;
    for (const Listing& l : listings[o]) {
      forCells(schedule.views[l.view], maps[l.view], l.index,
               [&](std::uint32_t h) { pass = std::max(pass, h); });
    }
    for (const Listing& l : listings[o]) {
      forCells(schedule.views[l.view], maps[l.view], l.index,
               [&](std::uint32_t& h) { h = pass + 1; });
      plan.passOf[l.view][l.index] = pass;
    }
    plan.passes = std::max(plan.passes, pass + 1);
  }
  return plan;
}

PassPlan onePassPerBrick(const BrickSchedule& schedule) {
  if (schedule.order != PassOrder::Brick) {
    throw Error("onePassPerBrick: the schedule's sub-buffers were made for passes by view");
  }
  PassPlan plan;
  for (const ViewSchedule& vs : schedule.views) {
    std::vector<std::uint32_t>& passes = plan.passOf.emplace_back();
    for (std::uint32_t b : vs.bricks) passes.push_back(schedule.renderIndex[b]);
  }
  plan.passes = static_cast<std::uint32_t>(schedule.renderOrder.size());
  return plan;
}

}  // namespace voxflow::lightfield
