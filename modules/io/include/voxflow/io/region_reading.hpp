#pragma once
// Reading a volume in parts (docs/distributed.md, "Each rank reads its piece"): the formats that
// store plain voxels (Inviwo .dat + raw, NRRD raw, uncompressed NIfTI, one component) can be
// read box by box straight from the file (ReadOptions::onDemand, Volume::readOnDemand), and the
// ranges of a volume read so come from its blocks, layer by layer, without holding it whole.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/io/stored_voxels.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {

// The voxels of a file stored plainly from byte `offset` on, x fastest, one component of
// `type` each: any box is read with one pread per row (per slice where the box spans whole
// rows) and converted as the whole-file readers convert it (convertVoxels). Infinite f32 voxels
// become NaN, as VolumeSource makes them for rendering. `reportAs` names the file in errors.
std::shared_ptr<const VoxelRegionReader> plainVoxelRegions(const std::filesystem::path& dataFile,
                                                           const std::filesystem::path& reportAs,
                                                           std::uint64_t offset, glm::ivec3 dims,
                                                           StoredType type, bool swap,
                                                           Scaling scaling);

// Read and discard, for a file that cannot be read in parts (gzip, several components, the
// formats libraries read): from `whole`, read from `file` with `options` (onDemand off), a volume
// read on demand with the same geometry, ranges, source description and block ranges, whose
// every box read decodes the file again and keeps only the box. `whole` can then be freed: a
// rank holds only what its piece needs, at the price of a decode per read. A colour volume
// comes back as it is (its colour is not re-read).
std::shared_ptr<Volume> readAndDiscard(const std::filesystem::path& file,
                                       const ReadOptions& options, std::shared_ptr<Volume> whole);

// The value ranges of the volume's blocks in the layers of blocks [layerFrom, layerTo) along z,
// and the range and non-finite count of their voxels. Blocks outside those layers are empty
// (+inf, -inf), so summaries of disjoint layers merge by min and max (and the counts by sum)
// into the whole volume's. Reads one layer at a time (Volume::voxelsOf).
struct RangeSummary {
  BlockRanges blocks;
  double min = 0.0, max = 0.0;  // of the finite voxels; min > max where there were none
  std::uint64_t nonFinite = 0;
};
RangeSummary summariseBlockLayers(const Volume& volume, int blockSize, int layerFrom, int layerTo);
// Gives the volume the summary's ranges (as computeRanges would find them, then the ranges its
// header states) and its block ranges, from which ESSInfoGenerator builds its statistics
// without a voxel pass.
void applySummary(Volume& volume, RangeSummary summary);
// The ranges the volume's header states (SourceDescription::statedDataRange, a data range is
// the value range too; then statedValueRange) over those it has.
void applyStatedRanges(Volume& volume);

}  // namespace voxflow::io
