#pragma once
// Region clustering of active leaves (thesis §6.4, chapter 6's first step): cover exactly the
// active cells of a grid with few axis-aligned boxes that do not overlap, so a BVH over the
// boxes stays small and a ray enters few of them.
//
// Two methods:
// - clusterGreedyCubes: the thesis's Algorithm 3 (cubes from the largest size down, each
//   window tested for "all active" with a 3D summed-area table and for "not yet taken" by its
//   eight corners), with the loop bounds fixed so that the last slab of cells on each axis is
//   covered. The baseline.
// - clusterRuns: boxes of any shape grown by merging: maximal runs along x per row, runs equal
//   in extent merged along y into rectangles per slice (slices in parallel), rectangles equal
//   in footprint merged along z. Linear in the cell count.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace voxflow::bvh {

// Cells [lo, hi) of the grid (cell indices, hi exclusive).
struct CellBox {
  glm::ivec3 lo{0};
  glm::ivec3 hi{0};
  std::int64_t volume() const {
    const glm::i64vec3 d = glm::i64vec3(hi - lo);
    return d.x * d.y * d.z;
  }
  bool operator==(const CellBox&) const = default;
};

struct ClusterStatistics {
  std::size_t cells = 0;
  std::size_t activeCells = 0;
  std::size_t boxes = 0;
  double ms = 0.0;
};

// `active` holds one flag per cell, x fastest (size gridDims.x * y * z). Throws voxflow::Error
// on a size mismatch. `maxCube` bounds the cube side tried first (the thesis's maxClusterSize;
// 0: the grid's smallest side).
std::vector<CellBox> clusterGreedyCubes(glm::ivec3 gridDims,
                                        const std::vector<std::uint8_t>& active,
                                        ClusterStatistics* stats = nullptr, int maxCube = 0);
std::vector<CellBox> clusterRuns(glm::ivec3 gridDims, const std::vector<std::uint8_t>& active,
                                 ClusterStatistics* stats = nullptr);

// One box per active cell (clustering off).
std::vector<CellBox> boxPerCell(glm::ivec3 gridDims, const std::vector<std::uint8_t>& active,
                                ClusterStatistics* stats = nullptr);

}  // namespace voxflow::bvh
