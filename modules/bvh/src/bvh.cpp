#include "voxflow/bvh/bvh.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <limits>
#include <tuple>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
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

// Bounds and counts of the boxes whose centres fall in each bin, per axis.
struct Bins {
  Float4 lo[3][kMaxBins], hi[3][kMaxBins];  // no initialisers: clear() sets the bins used
  std::uint32_t count[3][kMaxBins];
  int used = 0;
  bool on[3] = {false, false, false};  // the axes binned
  void clear(int bins, const bool axes[3]) {
    used = bins;
    for (int axis = 0; axis < 3; ++axis) {
      on[axis] = axes[axis];
      if (!on[axis]) continue;
      for (int b = 0; b < bins; ++b) {
        lo[axis][b] = Bounds{}.lo;
        hi[axis][b] = Bounds{}.hi;
        count[axis][b] = 0;
      }
    }
  }
  void add(int axis, int b, const Prim& p) {
    lo[axis][b] = vmin(lo[axis][b], p.lo);
    hi[axis][b] = vmax(hi[axis][b], p.hi);
    ++count[axis][b];
  }
  void merge(const Bins& o) {
    for (int axis = 0; axis < 3; ++axis) {
      if (!on[axis]) continue;
      for (int b = 0; b < used; ++b) {
        lo[axis][b] = vmin(lo[axis][b], o.lo[axis][b]);
        hi[axis][b] = vmax(hi[axis][b], o.hi[axis][b]);
        count[axis][b] += o.count[axis][b];
      }
    }
  }
};

// Ranges of at least this many boxes are binned in parallel chunks.
constexpr std::size_t kParallelBinning = 32768;
// Ranges of more boxes than this choose their split axis from about half as many of them.
constexpr std::size_t kSampledAxis = 1024;
// Ranges of at most this many boxes bin their widest axis only.
constexpr std::size_t kAllAxesFrom = 4;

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

  // Binned SAH over all three axes, bins spread over the bounds (not the centres' bounds: one
  // pass less per level). False: make `r` a leaf. Ranges above maxLeafBoxes are always split
  // (in half when their centres fall in one bin on every axis). The children's bounds come
  // from the bins, so each level reads its boxes twice (bin, partition). Trying every axis,
  // not only the widest, gives thin boxes spread through the volume (the frog's vessels and
  // bones) nodes that overlap less, so fewer of them lie across a ray. Large ranges choose the
  // axis from a sample of their boxes binned on all three and then bin every box on that axis
  // only, so the top levels cost what one axis costs.
  bool split(const Range& r, Range& left, Range& right) {
    const std::size_t count = r.count();
    const bool mustSplit = count > static_cast<std::size_t>(options_.maxLeafBoxes);
    const glm::vec3 extent = r.bounds.high() - r.bounds.low();
    // Few boxes need few bins; and only the bins used are initialised (per-node set-up of all
    // 32 would cost more than binning the small ranges near the leaves).
    const int bins = std::clamp(
        static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options_.bins), 2 * count)),
        2, kMaxBins);
    // With allAxes off only the widest axis is binned (the builder before December 2026); so
    // are ranges of at most kAllAxesFrom boxes, where three axes cost more build time than
    // they save traversal.
    const int widest =
        extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    bool axes[3];
    Float4 lo = {0.0f, 0.0f, 0.0f, 0.0f}, scale = {0.0f, 0.0f, 0.0f, 0.0f};
    for (int axis = 0; axis < 3; ++axis) {
      axes[axis] =
          extent[axis] > 0.0f && ((options_.allAxes && count > kAllAxesFrom) || axis == widest);
      lo[axis] = 2.0f * r.bounds.lo[axis];  // Prim::centre is doubled
      scale[axis] =
          axes[axis] ? static_cast<float>(bins) / (2.0f * extent[axis]) * (1.0f - 1e-6f) : 0.0f;
    }
    auto binOf = [&](const Prim& p, int axis) {
      return std::min(bins - 1, static_cast<int>((p.centre(axis) - lo[axis]) * scale[axis]));
    };
    // Boxes [begin, end) in steps of `stride` into `into`, on the axes `on` says.
    auto binRange = [&](std::size_t begin, std::size_t end, std::size_t stride, const bool on[3],
                        Bins& into) {
      into.clear(bins, on);
      const int single = on[0] + on[1] + on[2] == 1 ? (on[0] ? 0 : (on[1] ? 1 : 2)) : -1;
      if (single >= 0) {  // one axis (chosen from a sample, or allAxes off): one tight loop
        for (std::size_t i = begin; i < end; i += stride) {
          into.add(single, binOf(prims_[i], single), prims_[i]);
        }
        return;
      }
      for (std::size_t i = begin; i < end; i += stride) {
        const Prim& p = prims_[i];
        for (int axis = 0; axis < 3; ++axis) {
          if (on[axis]) into.add(axis, binOf(p, axis), p);
        }
      }
    };
    auto binAll = [&](const bool on[3], Bins& into) {
      if (count < kParallelBinning) {
        binRange(r.begin, r.end, 1, on, into);
        return;
      }
      // The top levels read every box and are not yet split into parallel subtrees: bin them in
      // parallel chunks and merge the chunks' bins.
      into = tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(r.begin, r.end, kParallelBinning / 4), Bins{},
          [&](const tbb::blocked_range<std::size_t>& chunk, Bins acc) {
            Bins part;
            binRange(chunk.begin(), chunk.end(), 1, on, part);
            if (acc.used == 0) return part;
            acc.merge(part);
            return acc;
          },
          [](Bins x, const Bins& y) {
            if (x.used == 0) return y;
            if (y.used != 0) x.merge(y);
            return x;
          });
    };
    Bins bins3;
    if (count > kSampledAxis && (axes[0] + axes[1] + axes[2]) > 1) {
      binRange(r.begin, r.end, count / (kSampledAxis / 2), axes, bins3);
      const Plane sampled = bestPlane(bins3, axes);
      if (sampled.plane >= 0) {
        for (int axis = 0; axis < 3; ++axis) axes[axis] = axis == sampled.axis;
      }
    }
    binAll(axes, bins3);
    const Plane best = bestPlane(bins3, axes);
    // A leaf tests every box; a split costs one node visit (taken as one box test) plus its
    // children's expected tests.
    const float area = r.bounds.area();
    if (best.plane < 0) return mustSplit && splitInHalf(r, left, right);
    if (!mustSplit && best.cost + area >= static_cast<float>(count) * area) return false;
    const auto first = prims_.begin() + static_cast<std::ptrdiff_t>(r.begin);
    const auto mid =
        std::partition(first, prims_.begin() + static_cast<std::ptrdiff_t>(r.end),
                       [&](const Prim& p) { return binOf(p, best.axis) < best.plane; });
    left = {r.begin, r.begin + static_cast<std::size_t>(mid - first), {}};
    right = {left.end, r.end, {}};
    for (int b = 0; b < bins; ++b) {
      Range& side = b < best.plane ? left : right;
      side.bounds.grow(bins3.lo[best.axis][b], bins3.hi[best.axis][b]);
    }
    return true;
  }

  struct Plane {
    int axis = -1;
    int plane = -1;  // the first bin on the right; -1: none separates the boxes
    float cost = std::numeric_limits<float>::max();
  };

  // The cheapest plane over the binned axes: a sweep from the right for suffix areas, then
  // from the left for the cost of each plane.
  static Plane bestPlane(const Bins& bins, const bool axes[3]) {
    Plane best;
    const int n = bins.used;
    for (int axis = 0; axis < 3; ++axis) {
      if (!axes[axis]) continue;
      std::array<float, kMaxBins> rightArea;
      std::array<std::uint32_t, kMaxBins> rightCount;
      rightArea[0] = 0.0f;
      rightCount[0] = 0;
      Bounds acc;
      std::uint32_t accCount = 0;
      for (int b = n - 1; b > 0; --b) {
        acc.grow(bins.lo[axis][b], bins.hi[axis][b]);
        accCount += bins.count[axis][b];
        rightArea[static_cast<std::size_t>(b)] = acc.area();
        rightCount[static_cast<std::size_t>(b)] = accCount;
      }
      Bounds leftBounds;
      std::uint32_t leftCount = 0;
      for (int b = 1; b < n; ++b) {
        leftBounds.grow(bins.lo[axis][b - 1], bins.hi[axis][b - 1]);
        leftCount += bins.count[axis][b - 1];
        const std::uint32_t rc = rightCount[static_cast<std::size_t>(b)];
        if (leftCount == 0 || rc == 0) continue;
        const float cost = static_cast<float>(leftCount) * leftBounds.area() +
                           static_cast<float>(rc) * rightArea[static_cast<std::size_t>(b)];
        if (cost < best.cost) best = {axis, b, cost};
      }
    }
    return best;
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

WideBvh collapseBvh(const Bvh& binary, int width) {
  if (width < 2 || width > 8) throw Error("BVH collapse: the width must be 2 to 8");
  WideBvh wide;
  wide.width = width;
  wide.boxes = binary.boxes;
  if (binary.nodes.empty()) return wide;
  // An item of a wide node under construction: a binary node (inner, or a leaf of several boxes
  // not yet opened) or one box.
  struct Item {
    std::int32_t node = -1;  // binary node index, or -1
    std::int32_t box = -1;   // box index when node is -1
  };
  auto area = [](glm::vec3 lo, glm::vec3 hi) {
    const glm::vec3 e = glm::max(hi - lo, glm::vec3(0.0f));
    return e.x * e.y + e.y * e.z + e.z * e.x;
  };
  auto sizeOpened = [&](std::int32_t node) {
    const BvhNode& n = binary.nodes[static_cast<std::size_t>(node)];
    return n.count == 0 ? 2 : n.count;
  };
  for (const BvhNode& n : binary.nodes) {
    if (n.count > width) {
      throw Error("BVH collapse: a leaf of " + std::to_string(n.count) +
                  " boxes does not fit a node of " + std::to_string(width));
    }
  }
  // Wide node w is made from binary node work[w].first at wide depth work[w].second; nodes are
  // numbered in the order they are made, so the root is 0. Items live in a fixed array: a
  // vector per node made the collapse cost more than the build.
  std::vector<std::pair<std::int32_t, int>> work;
  work.reserve(binary.nodes.size() / 2 + 1);
  work.emplace_back(0, 1);
  wide.children.reserve(binary.nodes.size() / 2 * static_cast<std::size_t>(width) +
                        static_cast<std::size_t>(width));
  std::array<Item, 16> items;  // width <= 8, and opening adds at most 8 - 1 before the check
  for (std::size_t w = 0; w < work.size(); ++w) {
    int n = 0;
    auto open = [&](std::int32_t node) {
      const BvhNode& bn = binary.nodes[static_cast<std::size_t>(node)];
      if (bn.count == 0) {
        items[static_cast<std::size_t>(n++)] = {bn.leftOrFirst, -1};
        items[static_cast<std::size_t>(n++)] = {bn.leftOrFirst + 1, -1};
      } else {
        for (std::int32_t k = 0; k < bn.count; ++k) {
          items[static_cast<std::size_t>(n++)] = {-1, bn.leftOrFirst + k};
        }
      }
    };
    open(work[w].first);
    while (true) {  // open the largest binary node that still fits
      int best = -1;
      float bestArea = -1.0f;
      for (int i = 0; i < n; ++i) {
        const Item& it = items[static_cast<std::size_t>(i)];
        if (it.node < 0 || n - 1 + sizeOpened(it.node) > width) continue;
        const BvhNode& bn = binary.nodes[static_cast<std::size_t>(it.node)];
        const float a = area(bn.lo, bn.hi);
        if (a > bestArea) {
          bestArea = a;
          best = i;
        }
      }
      if (best < 0) break;
      const std::int32_t node = items[static_cast<std::size_t>(best)].node;
      items[static_cast<std::size_t>(best)] = items[static_cast<std::size_t>(n - 1)];
      --n;
      open(node);
    }
    const std::size_t base = wide.children.size();
    wide.children.resize(base + static_cast<std::size_t>(width));
    for (int i = 0; i < width; ++i) {
      WideChild& c = wide.children[base + static_cast<std::size_t>(i)];
      c.siblings = n;
      if (i >= n) continue;  // an empty slot: zero bounds, which no ray enters
      const Item& it = items[static_cast<std::size_t>(i)];
      if (it.node < 0) {
        const CellBox& b = binary.boxes[static_cast<std::size_t>(it.box)];
        c.lo = glm::vec3(b.lo);
        c.hi = glm::vec3(b.hi);
        c.code = ~it.box;
        wide.depth = std::max(wide.depth, work[w].second);
      } else {
        const BvhNode& bn = binary.nodes[static_cast<std::size_t>(it.node)];
        c.lo = bn.lo;
        c.hi = bn.hi;
        c.code = static_cast<std::int32_t>(work.size());
        work.emplace_back(it.node, work[w].second + 1);
      }
    }
  }
  return wide;
}

std::string validateWideBvh(const WideBvh& wide) {
  if (wide.width < 2 || wide.width > 8) return "a width outside 2 to 8";
  if (wide.children.size() % static_cast<std::size_t>(wide.width) != 0) {
    return "a child array that is not whole nodes";
  }
  if (wide.boxes.empty()) return wide.children.empty() ? "" : "nodes but no boxes";
  if (wide.children.empty()) return "boxes but no nodes";
  const std::size_t nodes = wide.nodeCount();
  const auto width = static_cast<std::size_t>(wide.width);
  std::vector<int> seenBox(wide.boxes.size(), 0);
  std::vector<int> seenNode(nodes, 0);
  // (node, the bounds its parent gives it)
  std::vector<std::tuple<std::size_t, glm::vec3, glm::vec3>> stack{
      {0, glm::vec3(-std::numeric_limits<float>::max()),
       glm::vec3(std::numeric_limits<float>::max())}};
  while (!stack.empty()) {
    const auto [i, lo, hi] = stack.back();
    stack.pop_back();
    if (i >= nodes) return "a child index past the node array";
    if (++seenNode[i] > 1) return "node " + std::to_string(i) + " reached twice";
    const std::int32_t count = wide.children[i * width].siblings;
    if (count < 1 || count > wide.width) return "node " + std::to_string(i) + " has no children";
    for (std::size_t k = 0; k < static_cast<std::size_t>(count); ++k) {
      const WideChild& c = wide.children[i * width + k];
      if (c.siblings != count) return "node " + std::to_string(i) + " disagrees on its count";
      if (!glm::all(glm::lessThanEqual(lo, c.lo)) || !glm::all(glm::greaterThanEqual(hi, c.hi))) {
        return "node " + std::to_string(i) + " lies outside the bounds its parent gives it";
      }
      if (c.code < 0) {
        const auto b = static_cast<std::size_t>(~c.code);
        if (b >= wide.boxes.size()) return "a box index past the box array";
        if (++seenBox[b] > 1) return "box " + std::to_string(b) + " is a child twice";
        if (c.lo != glm::vec3(wide.boxes[b].lo) || c.hi != glm::vec3(wide.boxes[b].hi)) {
          return "box " + std::to_string(b) + "'s bounds are not its own";
        }
      } else {
        stack.emplace_back(static_cast<std::size_t>(c.code), c.lo, c.hi);
      }
    }
  }
  for (std::size_t b = 0; b < seenBox.size(); ++b) {
    if (seenBox[b] != 1) return "box " + std::to_string(b) + " is no node's child";
  }
  for (std::size_t i = 0; i < seenNode.size(); ++i) {
    if (seenNode[i] != 1) return "node " + std::to_string(i) + " is unreachable";
  }
  return "";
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
