#include "voxflow/bvh/cell_codes.hpp"

#include <algorithm>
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

std::vector<std::uint32_t> chessboardDistance(glm::ivec3 d,
                                              const std::vector<std::uint8_t>& covered) {
  const std::size_t cells = static_cast<std::size_t>(d.x) * d.y * d.z;
  if (covered.size() != cells) throw Error("chessboardDistance: the flags do not match the grid");
  constexpr std::uint32_t kFar = 0xffffffffu;
  std::vector<std::uint32_t> dist(cells);
  for (std::size_t i = 0; i < cells; ++i) dist[i] = covered[i] ? 0u : kFar;
  auto at = [&](int x, int y, int z) -> std::uint32_t& {
    return dist[(static_cast<std::size_t>(z) * d.y + y) * d.x + x];
  };
  // Two raster passes with the 13 neighbours before (then after) a cell, all at distance 1:
  // exact for the chessboard metric (every shortest chessboard path can be ordered so that
  // each pass sees its monotone part; Rosenfeld and Pfaltz's sequential transform in 3D).
  auto pass = [&](int sign) {
    const int z0 = sign > 0 ? 0 : d.z - 1, z1 = sign > 0 ? d.z : -1;
    const int y0 = sign > 0 ? 0 : d.y - 1, y1 = sign > 0 ? d.y : -1;
    const int x0 = sign > 0 ? 0 : d.x - 1, x1 = sign > 0 ? d.x : -1;
    for (int z = z0; z != z1; z += sign)
      for (int y = y0; y != y1; y += sign)
        for (int x = x0; x != x1; x += sign) {
          std::uint32_t& here = at(x, y, z);
          if (here == 0) continue;
          std::uint32_t best = here;
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;  // not before
                const int nx = x + sign * dx, ny = y + sign * dy, nz = z + sign * dz;
                if (nx < 0 || ny < 0 || nz < 0 || nx >= d.x || ny >= d.y || nz >= d.z) continue;
                const std::uint32_t n = at(nx, ny, nz);
                if (n != kFar && n + 1 < best) best = n + 1;
              }
          here = best;
        }
  };
  pass(1);
  pass(-1);
  return dist;
}

std::uint32_t boxCellCode(const CellBox& box, glm::ivec3 cell) {
  const glm::uvec3 below(cell - box.lo), above(box.hi - 1 - cell);
  std::uint32_t code = kCellInBox;
  for (int a = 0; a < 3; ++a) {
    code |= below[a] << (kBoxFaceBits * a);
    code |= above[a] << (kBoxFaceBits * (3 + a));
  }
  return code;
}

CellBox boxOfCellCode(std::uint32_t code, glm::ivec3 cell) {
  constexpr std::uint32_t kMask = (1u << kBoxFaceBits) - 1;
  CellBox box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = cell[a] - static_cast<int>((code >> (kBoxFaceBits * a)) & kMask);
    box.hi[a] = cell[a] + 1 + static_cast<int>((code >> (kBoxFaceBits * (3 + a))) & kMask);
  }
  return box;
}

std::vector<CellBox> splitBoxes(const std::vector<CellBox>& boxes, int maxSide) {
  if (maxSide < 1) throw Error("splitBoxes: a side of " + std::to_string(maxSide) + " cells");
  std::vector<CellBox> pieces;
  pieces.reserve(boxes.size());
  for (const CellBox& b : boxes) {
    const glm::ivec3 side = b.hi - b.lo;
    const glm::ivec3 n = (side + maxSide - 1) / maxSide;  // pieces per axis
    // Piece i of k along an axis of length L: [lo + i * L / k, lo + (i + 1) * L / k).
    auto cut = [&](int a, int i) {
      return b.lo[a] + static_cast<int>(i * static_cast<long>(side[a]) / n[a]);
    };
    for (int z = 0; z < n.z; ++z)
      for (int y = 0; y < n.y; ++y)
        for (int x = 0; x < n.x; ++x) {
          pieces.push_back(
              {{cut(0, x), cut(1, y), cut(2, z)}, {cut(0, x + 1), cut(1, y + 1), cut(2, z + 1)}});
        }
  }
  return pieces;
}

std::vector<std::uint32_t> boxCellCodes(glm::ivec3 gridDims, const std::vector<CellBox>& boxes) {
  const ess::OctreeLayout layout = ess::octreeLayout(gridDims);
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
    if (glm::any(glm::greaterThan(b.hi - b.lo, glm::ivec3(kMaxBoxSide)))) {
      throw Error("BVH grid: box " + std::to_string(k) + " " + boxText(b) + " is longer than " +
                  std::to_string(kMaxBoxSide) +
                  " cells on an axis, more than a cell code holds (splitBoxes cuts it)");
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
          codes[i] = boxCellCode(b, {x, y, z});
        }
  }
  // The empty cells' levels are the octree's skip levels over "covered": with no node marched
  // whole (a share of 1 is never exceeded), the walk from the root to an uncovered cell stops
  // at the largest node that holds no covered cell.
  const std::vector<std::uint32_t> unitVoxels(cells, 1);
  const std::vector<std::uint8_t> leafCodes =
      ess::octreeLeafCodes(layout, ess::octreeNodeFlags(layout, covered, unitVoxels, 1.0));
  // And the radius of the empty cube around each: the walk takes whichever of node and cube
  // the ray leaves later.
  const std::vector<std::uint32_t> dist = chessboardDistance(gridDims, covered);
  for (std::size_t i = 0; i < cells; ++i) {
    if (covered[i]) continue;
    const std::uint32_t radius = std::min<std::uint32_t>(dist[i] - 1, kMaxEmptyRadius);
    codes[i] = leafCodes[i] | radius << kEmptyRadiusShift;
  }
  return codes;
}

}  // namespace voxflow::bvh
