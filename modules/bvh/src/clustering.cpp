#include "voxflow/bvh/clustering.hpp"

#include <algorithm>
#include <chrono>
#include <string>
#include <tuple>

#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::bvh {

namespace {

using Clock = std::chrono::steady_clock;

std::size_t cellCount(glm::ivec3 d) {
  return static_cast<std::size_t>(d.x) * static_cast<std::size_t>(d.y) *
         static_cast<std::size_t>(d.z);
}

void checkInput(glm::ivec3 gridDims, const std::vector<std::uint8_t>& active) {
  if (glm::any(glm::lessThan(gridDims, glm::ivec3(1))) || active.size() != cellCount(gridDims)) {
    throw Error("clustering: " + std::to_string(active.size()) + " flags for a grid of " +
                std::to_string(gridDims.x) + " x " + std::to_string(gridDims.y) + " x " +
                std::to_string(gridDims.z) + " cells");
  }
}

void finish(ClusterStatistics* stats, glm::ivec3 gridDims, const std::vector<std::uint8_t>& active,
            std::size_t boxes, Clock::time_point t0) {
  if (!stats) return;
  stats->ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  stats->cells = active.size();
  stats->activeCells = 0;
  for (std::uint8_t a : active) stats->activeCells += a != 0;
  stats->boxes = boxes;
  (void)gridDims;
}

}  // namespace

std::vector<CellBox> boxPerCell(glm::ivec3 gridDims, const std::vector<std::uint8_t>& active,
                                ClusterStatistics* stats) {
  checkInput(gridDims, active);
  const auto t0 = Clock::now();
  std::vector<CellBox> boxes;
  std::size_t i = 0;
  for (int z = 0; z < gridDims.z; ++z)
    for (int y = 0; y < gridDims.y; ++y)
      for (int x = 0; x < gridDims.x; ++x, ++i)
        if (active[i]) boxes.push_back({{x, y, z}, {x + 1, y + 1, z + 1}});
  finish(stats, gridDims, active, boxes.size(), t0);
  return boxes;
}

std::vector<CellBox> clusterGreedyCubes(glm::ivec3 gridDims,
                                        const std::vector<std::uint8_t>& active,
                                        ClusterStatistics* stats, int maxCube) {
  checkInput(gridDims, active);
  const auto t0 = Clock::now();
  const glm::ivec3 d = gridDims;
  // Summed-area table with a zero border: sat(x, y, z) = active cells in [0, x) x [0, y) x [0, z).
  const glm::ivec3 s = d + 1;
  std::vector<std::uint32_t> sat(cellCount(s), 0);
  auto at = [&](int x, int y, int z) -> std::uint32_t& {
    return sat[(static_cast<std::size_t>(z) * s.y + y) * s.x + x];
  };
  for (int z = 1; z <= d.z; ++z)
    for (int y = 1; y <= d.y; ++y)
      for (int x = 1; x <= d.x; ++x) {
        const std::uint32_t a =
            active[(static_cast<std::size_t>(z - 1) * d.y + (y - 1)) * d.x + (x - 1)] != 0;
        at(x, y, z) = a + at(x - 1, y, z) + at(x, y - 1, z) + at(x, y, z - 1) -
                      at(x - 1, y - 1, z) - at(x - 1, y, z - 1) - at(x, y - 1, z - 1) +
                      at(x - 1, y - 1, z - 1);
      }
  auto sumBetween = [&](glm::ivec3 lo, glm::ivec3 hi) {
    return static_cast<std::int64_t>(at(hi.x, hi.y, hi.z)) - at(lo.x, hi.y, hi.z) -
           at(hi.x, lo.y, hi.z) - at(hi.x, hi.y, lo.z) + at(lo.x, lo.y, hi.z) +
           at(lo.x, hi.y, lo.z) + at(hi.x, lo.y, lo.z) - at(lo.x, lo.y, lo.z);
  };
  std::vector<std::uint8_t> open(active.begin(), active.end());  // not yet in a cluster
  auto isOpen = [&](int x, int y, int z) {
    return open[(static_cast<std::size_t>(z) * d.y + y) * d.x + x] != 0;
  };
  const int largest =
      maxCube > 0 ? std::min(maxCube, std::min({d.x, d.y, d.z})) : std::min({d.x, d.y, d.z});
  std::vector<CellBox> boxes;
  for (int c = largest; c >= 1; --c) {
    const std::int64_t volume = static_cast<std::int64_t>(c) * c * c;
    // `<=`: the thesis's pseudo-code stops one position early and so never covers the last
    // slab of cells on each axis with a cube of this size.
    for (int z = 0; z <= d.z - c; ++z)
      for (int y = 0; y <= d.y - c; ++y)
        for (int x = 0; x <= d.x - c; ++x) {
          if (!isOpen(x, y, z)) continue;
          const int x1 = x + c - 1, y1 = y + c - 1, z1 = z + c - 1;
          if (!isOpen(x1, y, z) || !isOpen(x, y1, z) || !isOpen(x1, y1, z) || !isOpen(x, y, z1) ||
              !isOpen(x1, y, z1) || !isOpen(x, y1, z1) || !isOpen(x1, y1, z1)) {
            continue;
          }
          const glm::ivec3 lo(x, y, z), hi = lo + c;
          if (sumBetween(lo, hi) != volume) continue;
          // All active, and no earlier cube (never smaller) can overlap it without holding one
          // of its corners, so none does: take it.
          boxes.push_back({lo, hi});
          for (int zz = z; zz <= z1; ++zz)
            for (int yy = y; yy <= y1; ++yy)
              std::fill_n(open.begin() + static_cast<std::ptrdiff_t>(
                                             (static_cast<std::size_t>(zz) * d.y + yy) * d.x + x),
                          c, std::uint8_t{0});
        }
  }
  finish(stats, gridDims, active, boxes.size(), t0);
  return boxes;
}

std::vector<CellBox> clusterRuns(glm::ivec3 gridDims, const std::vector<std::uint8_t>& active,
                                 ClusterStatistics* stats) {
  checkInput(gridDims, active);
  const auto t0 = Clock::now();
  const glm::ivec3 d = gridDims;
  // Per slice z: rectangles (x0, x1, y0, y1) from x-runs merged along y. A run continues the
  // rectangle of the previous row that has exactly its extent; rows' runs are sorted by x0, so
  // matching is a merge of two sorted lists.
  struct Rect {
    int x0, x1, y0, y1;
  };
  std::vector<std::vector<Rect>> slices(static_cast<std::size_t>(d.z));
  tbb::parallel_for(0, d.z, [&](int z) {
    std::vector<Rect>& done = slices[static_cast<std::size_t>(z)];
    std::vector<Rect> open, next;  // rectangles that reached the previous row, sorted by x0
    for (int y = 0; y <= d.y; ++y) {
      next.clear();
      std::size_t k = 0;
      if (y < d.y) {
        const std::uint8_t* row = active.data() + (static_cast<std::size_t>(z) * d.y + y) * d.x;
        for (int x = 0; x < d.x;) {
          if (!row[x]) {
            ++x;
            continue;
          }
          const int x0 = x;
          while (x < d.x && row[x]) ++x;
          // Close open rectangles that end before this run.
          while (k < open.size() && open[k].x0 < x0) done.push_back(open[k++]);
          if (k < open.size() && open[k].x0 == x0 && open[k].x1 == x) {
            Rect r = open[k++];
            r.y1 = y + 1;
            next.push_back(r);
          } else {
            next.push_back({x0, x, y, y + 1});
          }
        }
      }
      while (k < open.size()) done.push_back(open[k++]);
      std::swap(open, next);
    }
  });
  // Along z: a rectangle continues the box of the previous slice with the same footprint.
  struct Key {
    int x0, x1, y0, y1;
    bool operator<(const Key& o) const {
      return std::tie(y0, x0, y1, x1) < std::tie(o.y0, o.x0, o.y1, o.x1);
    }
    bool operator==(const Key&) const = default;
  };
  std::vector<CellBox> boxes;
  std::vector<std::pair<Key, std::size_t>> open, next;  // footprint -> box index, sorted
  for (int z = 0; z < d.z; ++z) {
    auto& rects = slices[static_cast<std::size_t>(z)];
    std::vector<Key> keys;
    keys.reserve(rects.size());
    for (const Rect& r : rects) keys.push_back({r.x0, r.x1, r.y0, r.y1});
    std::sort(keys.begin(), keys.end());
    next.clear();
    std::size_t k = 0;
    for (const Key& key : keys) {
      while (k < open.size() && open[k].first < key) ++k;
      if (k < open.size() && open[k].first == key) {
        boxes[open[k].second].hi.z = z + 1;
        next.push_back(open[k++]);
      } else {
        boxes.push_back({{key.x0, key.y0, z}, {key.x1, key.y1, z + 1}});
        next.emplace_back(key, boxes.size() - 1);
      }
    }
    std::swap(open, next);
    std::vector<Rect>().swap(rects);
  }
  finish(stats, gridDims, active, boxes.size(), t0);
  return boxes;
}

}  // namespace voxflow::bvh
