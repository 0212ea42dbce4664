#include "voxflow/distributed/partition.hpp"

#include <cmath>
#include <limits>

#include "voxflow/core/error.hpp"

namespace voxflow::distributed {

long long BrickBox::count() const {
  if (empty()) return 0;
  const glm::ivec3 n = hi - lo;
  return static_cast<long long>(n.x) * n.y * n.z;
}

KdPartition::KdPartition(glm::ivec3 grid, int ranks, const std::vector<double>& weights)
    : grid_(grid) {
  if (ranks < 1) throw Error("a partition needs at least one rank, got " + std::to_string(ranks));
  if (glm::any(glm::lessThan(grid, glm::ivec3(1)))) {
    throw Error("a partition needs a brick grid of at least one brick a side");
  }
  const auto bricks = static_cast<std::size_t>(grid.x) * grid.y * grid.z;
  if (!weights.empty() && weights.size() != bricks) {
    throw Error("a partition needs one weight per brick: " + std::to_string(weights.size()) +
                " for " + std::to_string(bricks) + " bricks");
  }
  pieces_.assign(static_cast<std::size_t>(ranks), BrickBox{});
  weights_.assign(static_cast<std::size_t>(ranks), 0.0);
  build(BrickBox{glm::ivec3(0), grid}, 0, ranks, weights);
}

double KdPartition::boxWeight(const BrickBox& box, const std::vector<double>& weights) const {
  if (weights.empty()) return static_cast<double>(box.count());
  double sum = 0.0;
  for (int z = box.lo.z; z < box.hi.z; ++z) {
    for (int y = box.lo.y; y < box.hi.y; ++y) {
      for (int x = box.lo.x; x < box.hi.x; ++x) {
        sum += weights[(static_cast<std::size_t>(z) * grid_.y + y) * grid_.x + x];
      }
    }
  }
  return sum;
}

int KdPartition::build(const BrickBox& box, int firstRank, int count,
                       const std::vector<double>& weights) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_.back().firstRank = firstRank;
  nodes_.back().rankCount = count;
  const glm::ivec3 extent = box.hi - box.lo;
  int axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (extent[a] > extent[axis]) axis = a;
  }
  if (count == 1 || extent[axis] < 2) {
    // One rank, or a single brick for several: the first takes it, the others get nothing (they
    // composite empty images and never wait on work that is not theirs).
    nodes_[static_cast<std::size_t>(index)].rank = firstRank;
    pieces_[static_cast<std::size_t>(firstRank)] = box;
    weights_[static_cast<std::size_t>(firstRank)] = boxWeight(box, weights);
    for (int r = firstRank + 1; r < firstRank + count; ++r) emptyRanks_.push_back(r);
    return index;
  }
  // Split the longest side where the low side's share of the weight comes closest to its share
  // of the ranks (by brick count where the box weighs nothing).
  const int lowRanks = count / 2;
  const double target = static_cast<double>(lowRanks) / count;
  std::vector<double> slab(static_cast<std::size_t>(extent[axis]), 0.0);
  double total = 0.0;
  for (int i = 0; i < extent[axis]; ++i) {
    BrickBox s = box;
    s.lo[axis] = box.lo[axis] + i;
    s.hi[axis] = s.lo[axis] + 1;
    slab[static_cast<std::size_t>(i)] = boxWeight(s, weights);
    total += slab[static_cast<std::size_t>(i)];
  }
  const bool byCount = !(total > 0.0);
  int best = 1;
  double bestMiss = std::numeric_limits<double>::infinity();
  double below = 0.0;
  for (int i = 1; i < extent[axis]; ++i) {
    below += byCount ? 1.0 : slab[static_cast<std::size_t>(i - 1)];
    const double share = below / (byCount ? extent[axis] : total);
    const double miss = std::abs(share - target);
    if (miss < bestMiss) {
      bestMiss = miss;
      best = i;
    }
  }
  BrickBox low = box, high = box;
  low.hi[axis] = box.lo[axis] + best;
  high.lo[axis] = box.lo[axis] + best;
  const int lowNode = build(low, firstRank, lowRanks, weights);
  const int highNode = build(high, firstRank + lowRanks, count - lowRanks, weights);
  Node& n = nodes_[static_cast<std::size_t>(index)];
  n.axis = axis;
  n.plane = box.lo[axis] + best;
  n.low = lowNode;
  n.high = highNode;
  return index;
}

std::vector<int> KdPartition::order(unsigned negativeAxes) const {
  std::vector<int> out;
  out.reserve(pieces_.size());
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const Node& n = nodes_[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (n.axis < 0) {
      out.push_back(n.rank);
      continue;
    }
    const bool negative = (negativeAxes >> n.axis) & 1u;
    // Pushed far side first, so the near side comes off the stack first.
    stack.push_back(negative ? n.low : n.high);
    stack.push_back(negative ? n.high : n.low);
  }
  out.insert(out.end(), emptyRanks_.begin(), emptyRanks_.end());
  return out;
}

int KdPartition::splitAxis(int a, int b) const {
  int node = 0;
  while (true) {
    const Node& n = nodes_[static_cast<std::size_t>(node)];
    if (n.axis < 0) return -1;
    const Node& low = nodes_[static_cast<std::size_t>(n.low)];
    const bool aLow = a < low.firstRank + low.rankCount, bLow = b < low.firstRank + low.rankCount;
    if (aLow != bLow) return n.axis;
    node = aLow ? n.low : n.high;
  }
}

PieceBounds pieceBounds(const KdPartition& partition, int rank, glm::ivec3 volumeDims,
                        int brickSize) {
  constexpr float kOpen = 1.0e30f;
  const BrickBox& b = partition.piece(rank);
  PieceBounds p;
  if (b.empty()) {
    p.lo = glm::vec3(kOpen);
    p.hi = glm::vec3(-kOpen);
    return p;
  }
  for (int a = 0; a < 3; ++a) {
    const double dims = volumeDims[a];
    p.lo[a] = b.lo[a] == 0 ? -kOpen : static_cast<float>(double(b.lo[a]) * brickSize / dims);
    p.hi[a] = b.hi[a] >= partition.grid()[a]
                  ? kOpen
                  : static_cast<float>(double(b.hi[a]) * brickSize / dims);
  }
  return p;
}

}  // namespace voxflow::distributed
