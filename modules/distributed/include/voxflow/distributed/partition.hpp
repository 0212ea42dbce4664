#pragma once
// The sort-last partition of a volume over ranks (docs/distributed.md): a k-d tree over the brick
// grid whose leaves are boxes of whole bricks, one per rank, balanced by a weight per brick (its
// active flag for the current transfer function, or one each). Every rank builds the same tree
// from the same inputs, so no rank sends another its piece. Convex pieces split each ray into
// one run of samples per rank, and the tree gives the order of those runs along any ray.
#include <glm/glm.hpp>
#include <vector>

namespace voxflow::distributed {

// Bricks [lo, hi) of the grid.
struct BrickBox {
  glm::ivec3 lo{0};
  glm::ivec3 hi{0};
  bool empty() const { return glm::any(glm::lessThanEqual(hi, lo)); }
  bool contains(glm::ivec3 b) const {
    return glm::all(glm::greaterThanEqual(b, lo)) && glm::all(glm::lessThan(b, hi));
  }
  long long count() const;
};

class KdPartition {
 public:
  // `grid` bricks a side, `ranks` pieces (some empty where there are more ranks than bricks),
  // `weights` one per brick with x fastest (empty: every brick weighs one).
  KdPartition(glm::ivec3 grid, int ranks, const std::vector<double>& weights = {});

  int ranks() const { return static_cast<int>(pieces_.size()); }
  glm::ivec3 grid() const { return grid_; }
  const BrickBox& piece(int rank) const { return pieces_.at(static_cast<std::size_t>(rank)); }
  double weight(int rank) const { return weights_.at(static_cast<std::size_t>(rank)); }
  // The ranks front to back along a ray running towards negative coordinates on the axes whose
  // bit (1 << axis) is set in `negativeAxes`: along such a ray each coordinate is monotone, so
  // at every split the ray meets the near side first. Ranks with empty pieces come last.
  std::vector<int> order(unsigned negativeAxes) const;
  // The axis of the split that separates ranks a and b: the lowest node whose subtree holds
  // both (its low side holds the lower ranks). -1 where no split does: one of them holds an empty
  // piece, so their order does not matter.
  int splitAxis(int a, int b) const;

 private:
  struct Node {
    int axis = -1;  // -1: a leaf
    int plane = 0;  // bricks below `plane` on `axis` are in `low`
    int low = -1, high = -1;
    int rank = -1;                     // a leaf's rank
    int firstRank = 0, rankCount = 0;  // the ranks of the subtree
  };
  int build(const BrickBox& box, int firstRank, int count, const std::vector<double>& weights);
  double boxWeight(const BrickBox& box, const std::vector<double>& weights) const;

  glm::ivec3 grid_;
  std::vector<Node> nodes_;
  std::vector<BrickBox> pieces_;
  std::vector<double> weights_;
  std::vector<int> emptyRanks_;
};

// A piece in the volume's texture coordinates, half-open: a sample at position p belongs to it
// when lo <= p < hi on every axis. Faces on the volume's boundary are open (+-1e30), so every
// sample of a ray belongs to exactly one piece, rounding and all. An empty piece owns nothing.
struct PieceBounds {
  glm::vec3 lo{0.0f};
  glm::vec3 hi{0.0f};
};
PieceBounds pieceBounds(const KdPartition& partition, int rank, glm::ivec3 volumeDims,
                        int brickSize);

}  // namespace voxflow::distributed
