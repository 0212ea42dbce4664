#pragma once
// The ranges of a volume read in parts, found by the ranks together (docs/distributed.md, "Each
// rank reads its piece"): what both source processors (one volume, a sequence's frames) do with a
// file they read on demand in a data-parallel run.
#include "voxflow/core/volume.hpp"
#include "voxflow/distributed/distributed_render.hpp"

namespace voxflow::distributed {

// Whether a source reads its file in parts (io::ReadOptions::onDemand): a data-parallel run whose
// ranks can merge ranges. (A view-parallel run renders the whole volume on every rank.)
bool readsInParts(const DistributedRender* ranks);

// Each rank reads its share of the layers of 8-voxel blocks of `volume` (read on demand) once;
// the ranks merge what they found (DistributedRender::combineRanges), so every rank holds the
// whole volume's ranges and block ranges, from which ESS and the partition follow alike on every
// rank, without holding its voxels. Alone, a rank reads the whole volume once. Collective: every
// rank calls it, in the same order.
void summariseOverRanks(Volume& volume, DistributedRender& ranks);

}  // namespace voxflow::distributed
