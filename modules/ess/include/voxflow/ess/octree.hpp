#pragma once
// An octree over the brick grid (thesis §5.3): level 0 holds one node per brick, each level
// above halves the grid (rounding up) until one node remains. The octree ray caster skips a
// node whose flag is clear, descends into one whose flag is set and marches every sample of a
// node whose active bricks fill most of it.
//
// Only active flags are stored: an inner node is active exactly when one of its children is,
// because testing the OR of the children's value bitmasks against a transfer function's
// "contributes" mask equals OR-ing the children's tests (intersection distributes over union).
// So per-node bitmasks would be redundant, and a transfer-function change rebuilds the flags
// from the bricks' active flags in one pass over 8/7 of the brick count.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/ess/brick_info.hpp"

namespace voxflow::ess {

struct OctreeLayout {
  std::vector<glm::ivec3> levelDims;     // level 0: the brick grid; the last level: 1x1x1
  std::vector<std::size_t> levelOffset;  // index of each level's first node
  std::size_t nodeCount = 0;

  int levels() const { return static_cast<int>(levelDims.size()); }
  std::size_t index(int level, glm::ivec3 cell) const {
    const glm::ivec3 d = levelDims[static_cast<std::size_t>(level)];
    return levelOffset[static_cast<std::size_t>(level)] +
           (static_cast<std::size_t>(cell.z) * d.y + cell.y) * d.x + cell.x;
  }
};

// Throws voxflow::Error for an empty grid.
OctreeLayout octreeLayout(glm::ivec3 gridDims);

// What the octree ray caster does at a node (one byte per node, glsl/octree_raycaster.comp).
enum class OctreeNode : std::uint8_t {
  Skip = 0,     // no active brick below: stepped over whole
  Descend = 1,  // some active bricks below: its children decide
  March = 2,    // marched every sample: a leaf that is active, or an inner node whose active
                // bricks hold more than `marchShare` of its voxels (docs/performance.md)
};

// One flag per node from one flag per brick in the brick grid's x-fastest order, and each
// brick's voxel count (bricks at the volume's far faces are smaller). An inner node is active
// when a brick below it is; it is marched whole when its active bricks hold more than
// `marchShare` of its voxels (marchShare >= 1: never; a share of 1 cannot exceed it). Parallel
// over each level. Throws voxflow::Error when the vectors do not match the grid.
std::vector<OctreeNode> octreeNodeFlags(const OctreeLayout& layout,
                                        const std::vector<std::uint8_t>& brickActive,
                                        const std::vector<std::uint32_t>& brickVoxels,
                                        double marchShare);

// What a ray at leaf b does, one byte per leaf in the brick grid's x-fastest order: the walk
// from the root down to b stops at the first node that is not descended into; the byte holds
// that node's level (bits 0-6) and whether it is marched (bit 7, kLeafMarched) or skipped. The
// octree ray caster reads one byte per step instead of descending level by level from where
// its last step left it, so each step crosses the largest node it can (docs/performance.md).
// Throws voxflow::Error when `flags` is not the layout's.
constexpr std::uint8_t kLeafMarched = 0x80;
std::vector<std::uint8_t> octreeLeafCodes(const OctreeLayout& layout,
                                          const std::vector<OctreeNode>& flags);

// Each brick's voxel count in the brick grid's x-fastest order (bricks at the volume's far faces
// are smaller): octreeNodeFlags' weights.
std::vector<std::uint32_t> brickVoxelCounts(const BrickStatistics& stats);

// The leaves a ray marches, one flag per leaf in x-fastest order: the active leaves and every
// leaf of a node marched whole at `marchShare` (octreeNodeFlags). The BVH clusters these, so
// that its boxes march what the octree marches, in fewer steps (docs/performance.md).
std::vector<std::uint8_t> octreeMarchedLeaves(const BrickStatistics& stats,
                                              const std::vector<std::uint8_t>& brickActive,
                                              double marchShare);

}  // namespace voxflow::ess
