#include "voxflow/bvh/cell_codes.hpp"

#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/ess/octree.hpp"

namespace voxflow::bvh {

namespace {

std::string boxText(const CellBox& b) {
  auto v = [](glm::ivec3 p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
           ")";
  };
  return "[" + v(b.lo) + ", " + v(b.hi) + ")";
}

}  // namespace

std::vector<std::uint32_t> boxCellCodes(glm::ivec3 gridDims, const std::vector<CellBox>& boxes) {
  const ess::OctreeLayout layout = ess::octreeLayout(gridDims);
  if (boxes.size() >= kCellInBox) {
    throw Error("BVH grid: " + std::to_string(boxes.size()) + " boxes do not fit a cell code");
  }
  const std::size_t cells = static_cast<std::size_t>(gridDims.x) * gridDims.y * gridDims.z;
  std::vector<std::uint32_t> codes(cells, 0);
  std::vector<std::uint8_t> covered(cells, 0);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const CellBox& b = boxes[k];
    if (glm::any(glm::lessThan(b.lo, glm::ivec3(0))) ||
        glm::any(glm::greaterThan(b.hi, gridDims)) || glm::any(glm::lessThanEqual(b.hi, b.lo))) {
      throw Error("BVH grid: box " + std::to_string(k) + " " + boxText(b) +
                  " is empty or reaches outside the grid of " + std::to_string(gridDims.x) + " x " +
                  std::to_string(gridDims.y) + " x " + std::to_string(gridDims.z) + " cells");
    }
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) {
          const std::size_t i = layout.index(0, {x, y, z});
          if (covered[i]) {
            throw Error("BVH grid: box " + std::to_string(k) + " " + boxText(b) +
                        " overlaps an earlier box at cell (" + std::to_string(x) + ", " +
                        std::to_string(y) + ", " + std::to_string(z) + ")");
          }
          covered[i] = 1;
          codes[i] = kCellInBox | static_cast<std::uint32_t>(k);
        }
  }
  // The empty cells' levels are the octree's skip levels over "covered": with no node marched
  // whole (a share of 1 is never exceeded), the walk from the root to an uncovered cell stops
  // at the largest node that holds no covered cell.
  const std::vector<std::uint32_t> unitVoxels(cells, 1);
  const std::vector<std::uint8_t> leafCodes =
      ess::octreeLeafCodes(layout, ess::octreeNodeFlags(layout, covered, unitVoxels, 1.0));
  for (std::size_t i = 0; i < cells; ++i) {
    if (!covered[i]) codes[i] = leafCodes[i];
  }
  return codes;
}

}  // namespace voxflow::bvh
