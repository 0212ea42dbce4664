#include "voxflow/bvh/bvh.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>

#include <tbb/task_group.h>

#include "voxflow/core/error.hpp"

namespace voxflow::bvh {

namespace {

struct Bounds {
  glm::vec3 lo{std::numeric_limits<float>::max()};
  glm::vec3 hi{-std::numeric_limits<float>::max()};
  void grow(const glm::vec3& l, const glm::vec3& h) {
    lo = glm::min(lo, l);
    hi = glm::max(hi, h);
  }
  void grow(const Bounds& b) { grow(b.lo, b.hi); }
  float area() const {
    const glm::vec3 e = glm::max(hi - lo, glm::vec3(0.0f));
    return e.x * e.y + e.y * e.z + e.z * e.x;
  }
};

// Subtrees of at least this many boxes are built as parallel tasks.
constexpr std::size_t kParallelBoxes = 4096;

class Builder {
 public:
  Builder(std::vector<CellBox>& boxes, const BvhBuildOptions& o)
      : boxes_(boxes), options_(o), nodes_(std::max<std::size_t>(2 * boxes.size(), 1)) {
    lo_.resize(boxes.size());
    hi_.resize(boxes.size());
    centre_.resize(boxes.size());
    order_.resize(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      lo_[i] = glm::vec3(boxes[i].lo);
      hi_[i] = glm::vec3(boxes[i].hi);
      centre_[i] = 0.5f * (lo_[i] + hi_[i]);
      order_[i] = static_cast<std::uint32_t>(i);
    }
  }

  Bvh run() {
    Bvh out;
    if (!boxes_.empty()) {
      next_ = 1;
      tbb::task_group tasks;
      build(0, 0, boxes_.size(), 1, tasks);
      tasks.wait();
      nodes_.resize(next_.load());
      std::vector<CellBox> sorted(boxes_.size());
      for (std::size_t i = 0; i < order_.size(); ++i) sorted[i] = boxes_[order_[i]];
      out.boxes = std::move(sorted);
      out.nodes = std::move(nodes_);
      out.depth = depth_.load();
    }
    return out;
  }

 private:
  void build(std::size_t node, std::size_t begin, std::size_t end, int depth,
             tbb::task_group& tasks) {
    Bounds bounds, centres;
    for (std::size_t i = begin; i < end; ++i) {
      const std::uint32_t p = order_[i];
      bounds.grow(lo_[p], hi_[p]);
      centres.grow(centre_[p], centre_[p]);
    }
    BvhNode& n = nodes_[node];
    n.lo = bounds.lo;
    n.hi = bounds.hi;
    const std::size_t count = end - begin;
    const std::size_t split = count > 1 ? chooseSplit(begin, end, bounds, centres) : begin;
    if (split == begin || split == end) {
      n.leftOrFirst = static_cast<std::int32_t>(begin);
      n.count = static_cast<std::int32_t>(count);
      int d = depth_.load();
      while (depth > d && !depth_.compare_exchange_weak(d, depth)) {
      }
      return;
    }
    const std::size_t left = next_.fetch_add(2);
    n.leftOrFirst = static_cast<std::int32_t>(left);
    n.count = 0;
    auto buildLeft = [=, this, &tasks] { build(left, begin, split, depth + 1, tasks); };
    if (split - begin >= kParallelBoxes) {
      tasks.run(buildLeft);
    } else {
      buildLeft();
    }
    build(left + 1, split, end, depth + 1, tasks);
  }

  // Binned SAH over the widest centroid axis; returns the partition point, or begin/end for a
  // leaf. Ranges above maxLeafBoxes are always split (by the median when centres coincide).
  std::size_t chooseSplit(std::size_t begin, std::size_t end, const Bounds& bounds,
                          const Bounds& centres) {
    const std::size_t count = end - begin;
    const bool mustSplit = count > static_cast<std::size_t>(options_.maxLeafBoxes);
    const glm::vec3 extent = centres.hi - centres.lo;
    const int axis =
        extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const auto first = order_.begin() + static_cast<std::ptrdiff_t>(begin);
    const auto last = order_.begin() + static_cast<std::ptrdiff_t>(end);
    if (!(extent[axis] > 0.0f)) {
      if (!mustSplit) return begin;
      return begin + count / 2;  // identical centres cannot happen for disjoint boxes, but be safe
    }
    const int bins = std::max(2, options_.bins);
    std::vector<Bounds> binBounds(static_cast<std::size_t>(bins));
    std::vector<std::size_t> binCount(static_cast<std::size_t>(bins), 0);
    const float scale = static_cast<float>(bins) / extent[axis] * (1.0f - 1e-6f);
    auto binOf = [&](std::uint32_t p) {
      return std::min(bins - 1, static_cast<int>((centre_[p][axis] - centres.lo[axis]) * scale));
    };
    for (std::size_t i = begin; i < end; ++i) {
      const std::uint32_t p = order_[i];
      const auto b = static_cast<std::size_t>(binOf(p));
      binBounds[b].grow(lo_[p], hi_[p]);
      ++binCount[b];
    }
    // Sweep from the right for suffix areas, then from the left for the cost of each plane.
    std::vector<float> rightArea(static_cast<std::size_t>(bins), 0.0f);
    std::vector<std::size_t> rightCount(static_cast<std::size_t>(bins), 0);
    Bounds acc;
    std::size_t accCount = 0;
    for (int b = bins - 1; b > 0; --b) {
      acc.grow(binBounds[static_cast<std::size_t>(b)]);
      accCount += binCount[static_cast<std::size_t>(b)];
      rightArea[static_cast<std::size_t>(b)] = acc.area();
      rightCount[static_cast<std::size_t>(b)] = accCount;
    }
    Bounds leftBounds;
    std::size_t leftCount = 0;
    float bestCost = std::numeric_limits<float>::max();
    int bestPlane = -1;
    for (int b = 1; b < bins; ++b) {
      leftBounds.grow(binBounds[static_cast<std::size_t>(b - 1)]);
      leftCount += binCount[static_cast<std::size_t>(b - 1)];
      if (leftCount == 0 || rightCount[static_cast<std::size_t>(b)] == 0) continue;
      const float cost = static_cast<float>(leftCount) * leftBounds.area() +
                         static_cast<float>(rightCount[static_cast<std::size_t>(b)]) *
                             rightArea[static_cast<std::size_t>(b)];
      if (cost < bestCost) {
        bestCost = cost;
        bestPlane = b;
      }
    }
    // A leaf tests every box; a split costs one node visit (taken as one box test) plus its
    // children's expected tests.
    const float leafCost = static_cast<float>(count) * bounds.area();
    if (bestPlane < 0) return mustSplit ? begin + count / 2 : begin;
    if (!mustSplit && bestCost + bounds.area() >= leafCost) return begin;
    const auto mid =
        std::partition(first, last, [&](std::uint32_t p) { return binOf(p) < bestPlane; });
    return begin + static_cast<std::size_t>(mid - first);
  }

  std::vector<CellBox>& boxes_;
  BvhBuildOptions options_;
  std::vector<BvhNode> nodes_;
  std::vector<glm::vec3> lo_, hi_, centre_;
  std::vector<std::uint32_t> order_;
  std::atomic<std::size_t> next_{1};
  std::atomic<int> depth_{0};
};

}  // namespace

Bvh buildBvh(std::vector<CellBox> boxes, const BvhBuildOptions& options) {
  if (options.maxLeafBoxes < 1 || options.bins < 2) {
    throw Error("BVH build: maxLeafBoxes must be at least 1 and bins at least 2");
  }
  const auto t0 = std::chrono::steady_clock::now();
  Builder builder(boxes, options);
  Bvh bvh = builder.run();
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
