#pragma once
// An octree over the brick grid (thesis §5.3): level 0 holds one node per brick, each level
// above halves the grid (rounding up) until one node remains. The octree ray caster skips a
// node whose flag is clear and descends into one whose flag is set.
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

// One bit per node (node i: bit i % 32 of word i / 32), from one flag per brick in the brick
// grid's x-fastest order. Parallel over each level.
std::vector<std::uint32_t> octreeActiveBits(const OctreeLayout& layout,
                                            const std::vector<std::uint8_t>& brickActive);

inline bool octreeBit(const std::vector<std::uint32_t>& bits, std::size_t node) {
  return (bits[node >> 5] >> (node & 31)) & 1u;
}

}  // namespace voxflow::ess
