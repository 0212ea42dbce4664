#pragma once
// Value ranges per block of a volume, known from its file without scanning the voxels: the
// active topology of a sparse format (a NanoVDB or OpenVDB tree's leaves and tiles). Readers
// attach it to the Volume's RepresentationCache; ESSInfoGenerator then builds its brick
// statistics from it instead of reading every voxel (docs/design-decisions.md, "Sparse files
// bring their own brick statistics").
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace voxflow {

struct BlockRanges {
  int blockSize = 8;       // voxels per block edge, blocks start at voxel 0
  glm::ivec3 gridDims{0};  // blocks per axis (the last ones may stick out of the volume)
  // Per block (x fastest), in data units: every voxel of the block lies in [min, max].
  std::vector<float> minValue, maxValue;
  std::size_t storedBlocks = 0;  // blocks the file stores voxel by voxel (the rest are tiles)
  std::string source;            // e.g. "NanoVDB leaves"
};

}  // namespace voxflow
