#pragma once
// What the sparse readers (NanoVDB in io, OpenVDB in the optional vdb module) share: a tree's
// active box, its index-to-world map, its 8^3 leaves with their value ranges, and a value lookup.
// densify() makes the dense volume over the leaf-aligned active box and attaches BlockRanges built
// from the leaves (and the tiles between them), so ESS never scans the voxels.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/volume.hpp"

namespace voxflow::io::detail {

struct SparseLeaf {
  glm::ivec3 origin;         // index coordinates, multiples of 8
  float minValue, maxValue;  // over its finite values (inactive ones included)
  std::uint32_t nonFinite = 0;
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

// The dense volume over the leaf-aligned active box. Its voxels live in anonymous memory that is
// only committed where written: leaves and non-zero tiles are filled, zero tiles stay untouched
// pages, so a fog volume (background 0) costs memory for its leaves only, whatever its box, and
// the brick pool, which reads only active bricks, never touches the rest. Data range and
// non-finite count come from the leaves and tiles, not from a pass over the voxels.
std::shared_ptr<Volume> densify(const SparseGrid& grid);

// Where a volume read on demand from a sparse grid takes each leaf-sized block's values: a
// leaf's, read from the file only now, or a tile's or the background's, from the nodes in
// memory. Called from several threads at once.
class SparseBlocks {
 public:
  virtual ~SparseBlocks() = default;
  // The 512 values of the block at index `origin` (a multiple of 8) into `values`, x fastest.
  virtual void block(glm::ivec3 origin, float* values) const = 0;
  // File bytes read so far (the nodes read when opened, and each leaf read).
  virtual std::uint64_t bytesRead() const = 0;
  // For messages: "'rocks.nvdb' (NanoVDB leaves, from byte 1234)".
  virtual std::string describe() const = 0;
};

// The volume over the same leaf-aligned active box as densify()'s, read on demand
// (Volume::readOnDemand): each box read takes only the leaves it meets from the file. Its
// ranges and block ranges are left to the caller (io::summariseBlockLayers), since a leaf's
// range needs its values. `grid.leaves` and `grid.makeLookup` are not used.
std::shared_ptr<Volume> sparseOnDemand(const SparseGrid& grid,
                                       std::shared_ptr<const SparseBlocks> blocks);

// A leaf's range and non-finite count from its 512 values.
SparseLeaf leafSummary(glm::ivec3 origin, const std::function<float(std::uint32_t)>& value);

}  // namespace voxflow::io::detail
