#pragma once
// Empty-space-skipping information (thesis §5.3, Figure 5.5): the volume split into bricks, and
// per brick the range and a bitmask of the normalised values its samples can take. A transfer
// function gives a "contributes" bitmask; a brick is active when the two share a bit.
//
// Conservative by construction: a trilinear sample inside a brick reads the voxels of one cell
// (2x2x2 voxels) in the brick or its one-voxel apron, and can take any value between that cell's
// minimum and maximum. So each cell sets every bin from its minimum's to its maximum's, and a
// brick is never inactive if any sample inside it could see a contributing value.
#include <cstdint>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/identity.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::ess {

// Voxel-derived statistics: computed once per volume, brick size and bin count.
struct BrickStatistics {
  glm::ivec3 volumeDims{0};
  int brickSize = 0;
  glm::ivec3 gridDims{0};  // bricks per axis; the far bricks may be partial
  int bins = 0;            // a multiple of 64
  int wordsPerBrick = 0;   // bins / 64
  // Per brick, over the samples its region can take (apron included), normalised values.
  std::vector<float> minValue;
  std::vector<float> maxValue;
  std::vector<std::uint64_t> masks;  // wordsPerBrick words per brick; bit b: bin b possible
  // Per brick, 16 bits: bit g is set when any bin of group g (bins g*bins/16 ...) is. The
  // active test reads these 2 bytes first and the full mask only where a group is partly
  // covered by the transfer function, so a TF change reads a fraction of the memory.
  std::vector<std::uint16_t> coarse;

  std::size_t brickCount() const { return minValue.size(); }
  std::size_t index(glm::ivec3 b) const {
    return (static_cast<std::size_t>(b.z) * gridDims.y + b.y) * gridDims.x + b.x;
  }
  glm::ivec3 coord(std::size_t i) const;
  // Voxel range [first, last] of brick b (without apron), clamped to the volume.
  glm::ivec3 firstVoxel(glm::ivec3 b) const { return b * brickSize; }
  glm::ivec3 lastVoxel(glm::ivec3 b) const { return glm::min((b + 1) * brickSize, volumeDims) - 1; }
  const std::uint64_t* mask(std::size_t brick) const {
    return masks.data() + brick * static_cast<std::size_t>(wordsPerBrick);
  }
};

// One multithreaded pass over the voxels. Throws voxflow::Error for a brick size outside
// [4, 256] or bins that are not a positive multiple of 64. Non-finite voxels (f32) are skipped:
// the ray casters treat them as empty.
std::shared_ptr<const BrickStatistics> computeBrickStatistics(const Volume& volume, int brickSize,
                                                              int bins = 64);

// Bricks (indices, ascending) whose footprint - the brick and its one-voxel apron, the voxels its
// cells read - differs between two volumes of one size and format: what a brick pool must
// re-upload between frames of a sequence. Throws voxflow::Error for volumes that differ in
// size or format. Parallel; reads each footprint row until the first difference.
std::vector<std::uint32_t> changedBricks(const Volume& previous, const Volume& next,
                                         const BrickStatistics& grid);

// Statistics of `next` from those of `previous`, re-reading only the changed bricks (listed in
// `changed`). When the volumes differ in size, format or value range, everything is recomputed
// and every brick is listed.
std::shared_ptr<const BrickStatistics> updateBrickStatistics(const Volume& previous,
                                                             const BrickStatistics& previousStats,
                                                             const Volume& next,
                                                             std::vector<std::uint32_t>& changed);

// Statistics from per-brick value ranges [minValue, maxValue] (normalised) instead of voxels:
// every bin the range touches is possible. For grids known without their voxels (sparse
// formats, analytic occupancy). Throws voxflow::Error on mismatched sizes or bad bins.
std::shared_ptr<const BrickStatistics> statisticsFromRanges(glm::ivec3 volumeDims, int brickSize,
                                                            std::vector<float> minValue,
                                                            std::vector<float> maxValue,
                                                            int bins = 64);

// Statistics of `volume` from the block ranges its reader attached (a sparse file's leaves and
// tiles, voxflow/core/block_ranges.hpp) instead of its voxels: each brick's range is the union
// of the blocks its region and one-voxel apron touch, normalised by the volume's value range.
// Null when the volume carries no block ranges.
std::shared_ptr<const BrickStatistics> statisticsFromBlockRanges(const Volume& volume,
                                                                 int brickSize, int bins = 64);

// Fills stats.coarse from stats.masks (computeBrickStatistics does this).
void buildCoarseMasks(BrickStatistics& stats);

// Bins (over [0,1] normalised value) in which `tf` can give alpha > 0, as the GL ray casters see
// it: through a LUT of `lutSize` entries, whose linear filtering reaches half a texel further
// than the transfer function itself (so each bin is widened by one LUT texel on each side).
std::vector<std::uint64_t> contributesMask(const TransferFunction& tf, int bins,
                                           int lutSize = 1024);

// Active flag per brick (1: some sample in it may contribute). Parallel; touches no voxel.
std::vector<std::uint8_t> activeBricks(const BrickStatistics& stats,
                                       const std::vector<std::uint64_t>& tfMask);
// The same into `out`, resized to the brick count: reusing `out` across TF changes saves the
// page faults of a fresh allocation (most of the cost on 16 M bricks).
void activeBricks(const BrickStatistics& stats, const std::vector<std::uint64_t>& tfMask,
                  std::vector<std::uint8_t>& out);

// The flags grown by one brick in every direction (the 26-neighbourhood): the bricks a shaded
// ray caster reads through a brick pool, since its central-difference gradient at a sample
// near a brick's face reaches one voxel into the neighbour. Separable, three passes.
std::vector<std::uint8_t> dilateBricks(glm::ivec3 gridDims, const std::vector<std::uint8_t>& flags);

// What flows between processors: the statistics plus the active flags for one transfer function.
struct BrickInfo {
  std::shared_ptr<const BrickStatistics> stats;
  std::vector<std::uint8_t> active;
  std::size_t activeCount = 0;
  // Bricks whose voxels changed since the generator's previous BrickInfo (frames of a sequence);
  // empty after a transfer-function-only change. When allChanged is set (the first volume, or
  // one of another size, format or value range) every brick counts as changed.
  std::vector<std::uint32_t> changedBricks;
  bool allChanged = true;
  // The volume these statistics describe, and the one changedBricks is relative to (the same
  // volume after a transfer-function-only change). A consumer holding the bricks of
  // `changedSince` may stream just the changed ones (gl::BrickPool::update).
  std::uint64_t volume = 0;        // Volume::identity() of the volume described
  std::uint64_t changedSince = 0;  // Volume::identity() changedBricks is relative to (0: none)
  // This info's identity (core/identity.hpp), for the caches built from it (octree nodes, BVH,
  // brick pool).
  std::uint64_t identity = nextIdentity();
  // The next frame's info, being computed in the background while this one renders (set when
  // the volume came from a sequence source that promised its next frame); consumers may start
  // their own work for that frame on it (LFDVR's brick schedule). Null on failure.
  std::shared_future<std::shared_ptr<BrickInfo>> next;
  // What the active flags were classified for: the bins (of stats->bins over the normalised
  // value) in which the generator's transfer function can be visible through its LUT
  // (contributesMask), and the generator's identifier, for messages. A consumer checks with
  // requireClassificationCovered that its own classification sees nothing outside them.
  std::vector<std::uint64_t> visibleBins;
  std::string madeBy;
};

// Throws voxflow::Error unless `info` was classified for a transfer function that covers the
// one `consumer` renders with (through a LUT of `lutSize` entries): every bin in which the
// consumer's transfer function can be visible must be visible in the generator's, else bricks
// it would sample are flagged inactive and skipped (a wrong image, silently). Equal transfer
// functions pass; so does a generator whose function is provably wider. The message names both
// processors, the values concerned and the fix.
void requireClassificationCovered(const BrickInfo& info, const TransferFunction& tf, int lutSize,
                                  const std::string& consumer);
// The same from a generator's visible bins (`bins` of them) and identifier, before any info
// exists (`voxflow validate`).
void requireClassificationCovered(const std::vector<std::uint64_t>& visibleBins, int bins,
                                  const std::string& madeBy, const TransferFunction& tf,
                                  int lutSize, const std::string& consumer);

}  // namespace voxflow::ess

namespace voxflow {
template <class T>
struct DataTypeName;
template <>
struct DataTypeName<ess::BrickInfo> {
  static constexpr const char* value = "BrickInfo";
};
}  // namespace voxflow
