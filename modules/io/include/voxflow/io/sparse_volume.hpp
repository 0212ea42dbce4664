#pragma once
// What the sparse readers (NanoVDB in io, OpenVDB in the optional vdb module) share: a tree's
// active box, its index-to-world map, its 8^3 leaves with their value ranges, and a value lookup.
// densify() makes the dense volume over the leaf-aligned active box and attaches BlockRanges built
// from the leaves (and the tiles between them), so ESS never scans the voxels.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/volume.hpp"

namespace voxflow::io::detail {

struct SparseLeaf {
  glm::ivec3 origin;  // index coordinates, multiples of 8
  float minValue, maxValue;
};

struct SparseGrid {
  std::string source;
  float background = 0.0f;
  glm::ivec3 indexMin{0}, indexMax{0};  // active voxels' box, inclusive
  glm::dvec3 axis[3];                   // world vector of one index step along each axis
  glm::dvec3 worldOfIndexZero{0.0};     // world position of voxel (0,0,0)'s centre
  std::vector<SparseLeaf> leaves;
  // Makes a value lookup (tile or background values where no leaf is) for the calling thread:
  // densify() calls it once per task, so lookups with caches (NanoVDB's and OpenVDB's
  // accessors) need not be thread-safe.
  std::function<std::function<float(const glm::ivec3&)>()> makeLookup;
};

std::shared_ptr<Volume> densify(const SparseGrid& grid);

}  // namespace voxflow::io::detail
