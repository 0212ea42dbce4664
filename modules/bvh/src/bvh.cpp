#include "voxflow/bvh/bvh.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <limits>

#include <tbb/task_group.h>

#include "voxflow/core/error.hpp"

namespace voxflow::bvh {

namespace {

// Four-float vectors (GCC/Clang vector extension): bounds grow with one min and one max
// instruction instead of three each, which matters in the binning loop. Lane 3 is unused.
using Float4 = float __attribute__((vector_size(16)));

Float4 vmin(Float4 a, Float4 b) {
  return a < b ? a : b;
}
Float4 vmax(Float4 a, Float4 b) {
  return a > b ? a : b;
}

struct Bounds {
  static constexpr float kBig = std::numeric_limits<float>::max();
  Float4 lo = {kBig, kBig, kBig, 0.0f};
  Float4 hi = {-kBig, -kBig, -kBig, 0.0f};
  void grow(Float4 l, Float4 h) {
    lo = vmin(lo, l);
    hi = vmax(hi, h);
  }
  void grow(const Bounds& b) { grow(b.lo, b.hi); }
  float area() const {
    const Float4 e = vmax(hi - lo, Float4{0.0f, 0.0f, 0.0f, 0.0f});
    return e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
  }
  glm::vec3 low() const { return {lo[0], lo[1], lo[2]}; }
  glm::vec3 high() const { return {hi[0], hi[1], hi[2]}; }
};

// Subtrees of at least this many boxes are built as parallel tasks.
constexpr std::size_t kParallelBoxes = 4096;
constexpr int kMaxBins = 32;

// A box as the builder sees it: 32 bytes, contiguous, partitioned in place (no index
// indirection). Its index rides in lane 3 of `lo` as a bit pattern (a denormal or zero as a
// float, so the min/max of bounds never meets a NaN; bounds ignore lane 3).
struct Prim {
  Float4 lo, hi;
  float centre(int axis) const { return lo[axis] + hi[axis]; }  // twice the centre
  std::uint32_t index() const {
    const float f = lo[3];
    std::uint32_t i;
    std::memcpy(&i, &f, sizeof i);
    return i;
  }
};

class Builder {
 public:
  Builder(const std::vector<CellBox>& boxes, const BvhBuildOptions& o)
      : options_(o), nodes_(std::max<std::size_t>(2 * boxes.size(), 1)), prims_(boxes.size()) {
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const glm::vec3 lo(boxes[i].lo), hi(boxes[i].hi);
      const auto index = static_cast<std::uint32_t>(i);
      float bits;
      std::memcpy(&bits, &index, sizeof bits);
      prims_[i] = {Float4{lo.x, lo.y, lo.z, bits}, Float4{hi.x, hi.y, hi.z, 0.0f}};
    }
  }

  Bvh run(const std::vector<CellBox>& boxes) {
    Bvh out;
    if (!prims_.empty()) {
      Range all{0, prims_.size(), {}};
      measure(all);
      tbb::task_group tasks;
      build(0, all, 1, tasks);
      tasks.wait();
      nodes_.resize(next_.load());
      out.boxes.resize(prims_.size());
      for (std::size_t i = 0; i < prims_.size(); ++i) out.boxes[i] = boxes[prims_[i].index()];
      out.nodes = std::move(nodes_);
      out.depth = depth_.load();
    }
    return out;
  }

 private:
  // Boxes [begin, end) with their bounds.
  struct Range {
    std::size_t begin, end;
    Bounds bounds;
    std::size_t count() const { return end - begin; }
  };

  void measure(Range& r) const {
    r.bounds = {};
    for (std::size_t i = r.begin; i < r.end; ++i) r.bounds.grow(prims_[i].lo, prims_[i].hi);
  }

  void build(std::size_t node, const Range& r, int depth, tbb::task_group& tasks) {
    BvhNode& n = nodes_[node];
    n.lo = r.bounds.low();
    n.hi = r.bounds.high();
    Range left, right;
    if (r.count() < 2 || !split(r, left, right)) {
      n.leftOrFirst = static_cast<std::int32_t>(r.begin);
      n.count = static_cast<std::int32_t>(r.count());
      int d = depth_.load();
      while (depth > d && !depth_.compare_exchange_weak(d, depth)) {
      }
      return;
    }
    const std::size_t child = next_.fetch_add(2);
    n.leftOrFirst = static_cast<std::int32_t>(child);
    n.count = 0;
    if (left.count() >= kParallelBoxes && right.count() >= kParallelBoxes) {
      tasks.run([=, this, &tasks] { build(child, left, depth + 1, tasks); });
    } else {
      build(child, left, depth + 1, tasks);
    }
    build(child + 1, right, depth + 1, tasks);
  }

  // The fallback when no plane separates the boxes: the range's two halves.
  bool splitInHalf(const Range& r, Range& left, Range& right) const {
    left = {r.begin, r.begin + r.count() / 2, {}};
    right = {left.end, r.end, {}};
    measure(left);
    measure(right);
    return true;
  }

  // Binned SAH over the widest axis, bins spread over the bounds (not the centres' bounds:
  // one pass less per level). False: make `r` a leaf. Ranges above maxLeafBoxes are always
  // split (by the median when their centres fall in one bin). The children's bounds come from
  // the bins, so each level reads its boxes twice (bin, partition).
  bool split(const Range& r, Range& left, Range& right) {
    const std::size_t count = r.count();
    const bool mustSplit = count > static_cast<std::size_t>(options_.maxLeafBoxes);
    const glm::vec3 extent = r.bounds.high() - r.bounds.low();
    const int axis =
        extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    if (!(extent[axis] > 0.0f)) {
      // Identical centres cannot happen for disjoint boxes, but be safe.
      return mustSplit && splitInHalf(r, left, right);
    }
    // Few boxes need few bins; and only the bins used are initialised (per-node set-up of all
    // 32 would cost more than binning the small ranges near the leaves).
    const int bins = std::clamp(
        static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options_.bins), 2 * count)),
        2, kMaxBins);
    Float4 binLo[kMaxBins], binHi[kMaxBins];  // no initialisers: only `bins` are set
    std::uint32_t binCount[kMaxBins];
    for (int b = 0; b < bins; ++b) {
      binLo[b] = Bounds{}.lo;
      binHi[b] = Bounds{}.hi;
      binCount[b] = 0;
    }
    const float lo = 2.0f * r.bounds.lo[axis];  // Prim::centre is doubled
    const float scale = static_cast<float>(bins) / (2.0f * extent[axis]) * (1.0f - 1e-6f);
    auto binOf = [&](const Prim& p) {
      return std::min(bins - 1, static_cast<int>((p.centre(axis) - lo) * scale));
    };
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const Prim& p = prims_[i];
      const auto b = static_cast<std::size_t>(binOf(p));
      binLo[b] = vmin(binLo[b], p.lo);
      binHi[b] = vmax(binHi[b], p.hi);
      ++binCount[b];
    }
    // Sweep from the right for suffix areas, then from the left for the cost of each plane.
    std::array<float, kMaxBins> rightArea;
    std::array<std::uint32_t, kMaxBins> rightCount;
    rightArea[0] = 0.0f;
    rightCount[0] = 0;
    Bounds acc;
    std::uint32_t accCount = 0;
    for (int b = bins - 1; b > 0; --b) {
      acc.grow(binLo[b], binHi[b]);
      accCount += binCount[static_cast<std::size_t>(b)];
      rightArea[static_cast<std::size_t>(b)] = acc.area();
      rightCount[static_cast<std::size_t>(b)] = accCount;
    }
    Bounds leftBounds;
    std::uint32_t leftCount = 0;
    float bestCost = std::numeric_limits<float>::max();
    int bestPlane = -1;
    for (int b = 1; b < bins; ++b) {
      leftBounds.grow(binLo[b - 1], binHi[b - 1]);
      leftCount += binCount[static_cast<std::size_t>(b - 1)];
      const std::uint32_t rc = rightCount[static_cast<std::size_t>(b)];
      if (leftCount == 0 || rc == 0) continue;
      const float cost = static_cast<float>(leftCount) * leftBounds.area() +
                         static_cast<float>(rc) * rightArea[static_cast<std::size_t>(b)];
      if (cost < bestCost) {
        bestCost = cost;
        bestPlane = b;
      }
    }
    // A leaf tests every box; a split costs one node visit (taken as one box test) plus its
    // children's expected tests.
    const float area = r.bounds.area();
    if (bestPlane < 0) return mustSplit && splitInHalf(r, left, right);
    if (!mustSplit && bestCost + area >= static_cast<float>(count) * area) return false;
    const auto first = prims_.begin() + static_cast<std::ptrdiff_t>(r.begin);
    const auto mid = std::partition(first, prims_.begin() + static_cast<std::ptrdiff_t>(r.end),
                                    [&](const Prim& p) { return binOf(p) < bestPlane; });
    left = {r.begin, r.begin + static_cast<std::size_t>(mid - first), {}};
    right = {left.end, r.end, {}};
    for (int b = 0; b < bins; ++b) {
      Range& side = b < bestPlane ? left : right;
      side.bounds.grow(binLo[b], binHi[b]);
    }
    return true;
  }

  BvhBuildOptions options_;
  std::vector<BvhNode> nodes_;
  std::vector<Prim> prims_;
  std::atomic<std::size_t> next_{1};
  std::atomic<int> depth_{0};
};

}  // namespace

Bvh buildBvh(const std::vector<CellBox>& boxes, const BvhBuildOptions& options) {
  if (options.maxLeafBoxes < 1 || options.bins < 2 || options.bins > kMaxBins) {
    throw Error("BVH build: maxLeafBoxes must be at least 1 and bins between 2 and " +
                std::to_string(kMaxBins));
  }
  if (boxes.size() >= 0x7F800000u) {  // the index must stay a finite float's bit pattern
    throw Error("BVH build: " + std::to_string(boxes.size()) + " boxes are too many");
  }
  const auto t0 = std::chrono::steady_clock::now();
  Builder builder(boxes, options);
  Bvh bvh = builder.run(boxes);
  bvh.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return bvh;
}

std::string validateBvh(const Bvh& bvh) {
  if (bvh.boxes.empty()) return bvh.nodes.empty() ? "" : "nodes but no boxes";
  if (bvh.nodes.empty()) return "boxes but no nodes";
  std::vector<int> seenBox(bvh.boxes.size(), 0);
  std::vector<int> seenNode(bvh.nodes.size(), 0);
  std::vector<std::size_t> stack{0};
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    if (i >= bvh.nodes.size()) return "a child index past the node array";
    if (++seenNode[i] > 1) return "node " + std::to_string(i) + " reached twice";
    const BvhNode& n = bvh.nodes[i];
    auto contains = [&](const glm::vec3& lo, const glm::vec3& hi) {
      return glm::all(glm::lessThanEqual(n.lo, lo)) && glm::all(glm::greaterThanEqual(n.hi, hi));
    };
    if (n.count > 0) {
      for (std::int32_t k = 0; k < n.count; ++k) {
        const auto b = static_cast<std::size_t>(n.leftOrFirst + k);
        if (b >= bvh.boxes.size()) return "a leaf's box index past the box array";
        if (++seenBox[b] > 1) return "box " + std::to_string(b) + " in two leaves";
        if (!contains(glm::vec3(bvh.boxes[b].lo), glm::vec3(bvh.boxes[b].hi))) {
          return "leaf " + std::to_string(i) + " does not contain its box " + std::to_string(b);
        }
      }
    } else {
      for (int c = 0; c < 2; ++c) {
        const auto child = static_cast<std::size_t>(n.leftOrFirst + c);
        if (child >= bvh.nodes.size()) return "a child index past the node array";
        if (!contains(bvh.nodes[child].lo, bvh.nodes[child].hi)) {
          return "node " + std::to_string(i) + " does not contain child " + std::to_string(child);
        }
        stack.push_back(child);
      }
    }
  }
  for (std::size_t b = 0; b < seenBox.size(); ++b) {
    if (seenBox[b] != 1) return "box " + std::to_string(b) + " is in no leaf";
  }
  for (std::size_t i = 0; i < seenNode.size(); ++i) {
    if (seenNode[i] != 1) return "node " + std::to_string(i) + " is unreachable";
  }
  return "";
}

}  // namespace voxflow::bvh
