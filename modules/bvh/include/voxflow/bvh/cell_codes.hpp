#pragma once
// The grid traversal of the BVH ray caster (docs/design-decisions.md, "The BVH's traversal"):
// instead of a tree, a ray finds its next box by walking the cell grid, one code per cell.
// - A cell inside box k holds kCellInBox | k: the ray takes box k whole and continues from its
//   exit.
// - A cell outside every box holds the level of the largest node around it, in the octree over
//   the grid (ess::octreeLayout), that meets no box: the ray crosses that node in one step.
// So the boxes a ray takes, and their order, are the tree traversals' own, found with one fetch
// per step instead of a node's children tested and queued.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/bvh/clustering.hpp"

namespace voxflow::bvh {

inline constexpr std::uint32_t kCellInBox = 0x80000000u;

// One code per cell, x fastest. Throws voxflow::Error when a box is empty, reaches outside the
// grid or overlaps another (the clusterings never make such boxes), or when there are more
// boxes than a code can name.
std::vector<std::uint32_t> boxCellCodes(glm::ivec3 gridDims, const std::vector<CellBox>& boxes);

}  // namespace voxflow::bvh
