#pragma once
// The grid traversal of the BVH ray caster (docs/design-decisions.md, "The BVH's traversal"):
// instead of a tree, a ray finds its next box by walking the cell grid, one code per cell.
// - A cell inside a box holds kCellInBox and the box's extent around the cell, five bits for
//   each of its six faces (cells below and above the cell on each axis): the ray takes the box
//   whole and continues from its exit, with no second fetch for the box's bounds (on llvmpipe a
//   fetch costs about as much as a sample, and a box's two would be taken by every lane of a
//   SIMD group that has one lane in a box). Boxes are at most kMaxBoxSide cells a side
//   (splitBoxes).
// - A cell outside every box holds the level of the largest node around it, in the octree over
//   the grid (ess::octreeLayout), that meets no box, and the radius of the largest empty cube
//   centred on it: the ray crosses whichever of the two it leaves later in one step (the cube
//   helps where the cell lies near the far faces of its node).
// So the boxes a ray takes, and their order, are the tree traversals' own, found with one fetch
// per step instead of a node's children tested and queued.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/bvh/clustering.hpp"

namespace voxflow::bvh {

inline constexpr std::uint32_t kCellInBox = 0x80000000u;
inline constexpr int kBoxFaceBits = 5;
inline constexpr int kMaxBoxSide = 1 << kBoxFaceBits;
// An empty cell's code: its node's level in the low bits, and from kEmptyRadiusShift up the
// radius r of the empty cube of cells [cell - r, cell + r] around it (the chessboard distance to
// the nearest box, less one), capped at kMaxEmptyRadius.
inline constexpr int kEmptyRadiusShift = 5;
inline constexpr std::uint32_t kMaxEmptyRadius = (1u << (31 - kEmptyRadiusShift)) - 1;

// Per cell, x fastest, the chessboard (L-infinity) distance in cells to the nearest covered
// cell: 0 on covered cells, 0xffffffff where none is covered.
std::vector<std::uint32_t> chessboardDistance(glm::ivec3 gridDims,
                                              const std::vector<std::uint8_t>& covered);

// The code of `cell` in `box`, and the box a code names around its cell (the shader's decoding,
// glsl/lib/bvh_cells.glsl).
std::uint32_t boxCellCode(const CellBox& box, glm::ivec3 cell);
CellBox boxOfCellCode(std::uint32_t code, glm::ivec3 cell);

// The boxes cut into pieces of at most maxSide cells a side, near-equal along each axis; they
// cover the same cells.
std::vector<CellBox> splitBoxes(const std::vector<CellBox>& boxes, int maxSide = kMaxBoxSide);

// One code per cell, x fastest. Throws voxflow::Error when a box is empty, longer than
// kMaxBoxSide on an axis, reaches outside the grid or overlaps another (the clusterings never
// make such boxes; splitBoxes shortens long ones).
std::vector<std::uint32_t> boxCellCodes(glm::ivec3 gridDims, const std::vector<CellBox>& boxes);

}  // namespace voxflow::bvh
