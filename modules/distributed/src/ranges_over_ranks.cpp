#include "voxflow/distributed/ranges_over_ranks.hpp"

#include "voxflow/io/region_reading.hpp"

namespace voxflow::distributed {

bool readsInParts(const DistributedRender* ranks) {
  return ranks && ranks->combinesRanges() && !ranks->splitsViews();
}

void summariseOverRanks(Volume& v, DistributedRender& ranks) {
  constexpr int kBlock = 8;
  // Alone, a rank's piece is the whole volume: read it once, and find the ranges in memory.
  if (ranks.ranks() == 1) v.makeResident(glm::ivec3(0), v.dimensions());
  const int layers = (v.dimensions().z + kBlock - 1) / kBlock;
  const auto share = [&](int r) {
    return static_cast<int>(static_cast<long long>(layers) * r / ranks.ranks());
  };
  io::RangeSummary s =
      io::summariseBlockLayers(v, kBlock, share(ranks.rank()), share(ranks.rank() + 1));
  ranks.combineRanges(s.blocks.minValue, s.blocks.maxValue, s.min, s.max, s.nonFinite);
  io::applySummary(v, std::move(s));
}

}  // namespace voxflow::distributed
