#include "bvh/bvh_raycaster.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "voxflow/bvh/cell_codes.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/ess/octree.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {

const ProcessorInfo& BvhRaycaster::processorInfo() {
  static const ProcessorInfo info{
      "BvhRaycaster",
      "BVH Raycaster",
      "raycasting",
      "Empty-space skipping with a clustered bounding-volume hierarchy (thesis chapter 6). The "
      "active bricks of brickInfo (below marchNodesAboveOccupancy 1, with every brick of the "
      "octree nodes they mostly fill, as the octree caster marches them) are clustered into "
      "disjoint boxes (run merging by default, or the thesis's greedy cubes, or one box per "
      "brick), and each ray takes the boxes it crosses in order, marches each with the global "
      "sample phase and continues from its exit. By default (traversal: grid) the ray finds them "
      "by walking the brick grid, whose cells hold their box's bounds, or the largest empty "
      "octree node and the largest empty cube around them (one fetch a step); traversal: frontier "
      "builds a binned-SAH "
      "BVH over the boxes on the CPU, collapsed into nodes of up to nodeWidth children, and "
      "takes the boxes nearest first from a queue of the nodes and boxes met (the thesis's "
      "next-box-after-s descent remains as traversal: restart). Either way it takes "
      "brute force's own samples minus those in inactive bricks. The boxes (and the BVH or the "
      "cell codes) are rebuilt whenever the brick info changes (a new transfer function or "
      "volume). Dense volumes (marchAboveOccupancy) march from the first to the last box of each "
      "ray with the grid walk, and every sample with the tree traversals. Samples the dense "
      "texture by default, as the "
      "other casters do (faster on a CPU, and colour volumes work); volumeSampling: pool keeps "
      "only active bricks on the GPU, as the thesis does.",
      false,
      true};
  return info;
}

BvhRaycaster::BvhRaycaster()
    : clustering("clustering", "Clustering",
                 {{Clustering::Runs, "runs",
                   "merge runs of active bricks along x, then y, then z (fewest boxes)"},
                  {Clustering::GreedyCubes, "greedyCubes",
                   "the thesis's greedy cubes, largest first (Algorithm 3)"},
                  {Clustering::Off, "off", "one box per active brick"}},
                 Clustering::Runs, "How the active bricks become the BVH's boxes."),
      traversal("traversal", "Traversal",
                {{Traversal::Grid, "grid",
                  "the ray walks the brick grid, whose cells hold the bounds of the box they lie "
                  "in, or the largest empty octree node and empty cube around them: one fetch "
                  "per box or empty region crossed, and no tree (fastest on llvmpipe, "
                  "docs/performance.md)"},
                 {Traversal::Frontier, "frontier",
                  "the BVH: nodes of nodeWidth children, the nodes and boxes met queued nearest "
                  "first, each node read once per ray"},
                 {Traversal::Restart, "restart",
                  "the thesis's next box after s over the binary tree, from the root for every "
                  "few boxes (for comparison)"}},
                Traversal::Grid,
                "How a ray finds the boxes it crosses, in order: the same boxes, the same "
                "samples and the same image whichever it is.",
                InvalidationLevel::Resources),
      nodeWidth("nodeWidth", "Node width", 4, 2, 8,
                "Children per node of the frontier traversal's tree (boxes are children too)."),
      queueEntries("queueEntries", "Queue entries", 8, 4, 32,
                   "Nodes and boxes a ray of the frontier traversal keeps queued, a multiple of "
                   "4. When the queue overflows, the farthest entries are dropped and found "
                   "again by a descent from the root past the nearest dropped one: the image "
                   "stays exact, and a longer queue costs every push more.",
                   InvalidationLevel::Resources),
      maxLeafBoxes("maxLeafBoxes", "Boxes per BVH leaf", 2, 1, 16,
                   "At most this many boxes in a leaf of the binary tree (capped by nodeWidth "
                   "for the frontier traversal, whose nodes open the leaves into boxes)."),
      traversalStatistics("traversalStatistics", "Traversal statistics", false,
                          "Also write the statistics image, a heat map of boxes entered per ray "
                          "(compiles a shader variant that counts).",
                          InvalidationLevel::Resources),
      marchAboveOccupancy("marchAboveOccupancy", "March above occupancy", 0.5, 0.0, 1.0,
                          kMarchAboveOccupancyHelp, InvalidationLevel::Output),
      marchNodesAboveOccupancy(
          "marchNodesAboveOccupancy", "March nodes above occupancy", 1.0, 0.0, 1.0,
          "Below 1: the bricks of an octree node over the brick grid whose active bricks hold "
          "more than this share of its voxels are clustered whole, inactive ones too, as the "
          "octree caster marches that node at the same share: the BVH then takes the octree's "
          "samples in fewer steps (the samples added are transparent, so the image is "
          "unchanged). 1 (the default): the boxes cover the active bricks exactly, fewer samples "
          "than the octree's; with the grid walk's empty cubes that took no more steps on the "
          "peer volumes and was as fast or faster (docs/performance.md).",
          InvalidationLevel::Output) {
  addPort(brickInfo);
  addPort(statistics);
  addProperty(clustering);
  addProperty(traversal);
  addProperty(nodeWidth);
  addProperty(queueEntries);
  addProperty(maxLeafBoxes);
  addProperty(traversalStatistics);
  addProperty(marchAboveOccupancy);
  addProperty(marchNodesAboveOccupancy);
}

int BvhRaycaster::iterationsPerStep() const {
  // Frontier: the queue's pop and reset (kQueue vectors each), and one push (kQueue) for each of
  // up to nodeWidth children. Restart: up to maxLeafBoxes leaf boxes, each inserted into the
  // batch of 4, and one stack pop. Either way, the box a step leads to adjusts its first and
  // last sample index (a few iterations) and one pass of the loop that marches boxes.
  constexpr int kPerBox = 6;
  // Grid: one pass of the walk's loop, which may also end a window (as the octree's walk).
  if (traversal.value() == Traversal::Grid) return 2;
  if (traversal.value() == Traversal::Frontier) {
    const int queue = std::max(queueEntries.get() / 4, 1);
    return 1 + 2 * queue + nodeWidth.get() * (1 + queue) + kPerBox;
  }
  constexpr int kBatch = 4;  // BVH_BATCH
  return 2 + std::min(maxLeafBoxes.get(), 16) * (1 + kBatch) + kPerBox;
}

double BvhRaycaster::traversalLoopIterations(const Volume&, const ess::BrickInfo*) const {
  return static_cast<double>(kLeastSteps) * iterationsPerStep();
}

void BvhRaycaster::process(EvaluationContext& ctx) {
  auto info = brickInfo.require();
  const bool counting = traversalStatistics.get();
  const bool frontier = traversal.value() == Traversal::Frontier;
  const bool grid = traversal.value() == Traversal::Grid;
  // Dense, the grid traversal's point samples march from the first to the last box along each
  // ray (CLIPPED_MARCH, as the octree caster does); the tree traversals, and pre-integrated
  // segments, march through brute force's shader.
  bool clipped = false;
  if (grid && classification.value() != Classification::PreIntegrated) {
    clipped = chooseMarch(ctx, *info, marchAboveOccupancy.get(),
                          "every sample from the first to the last box of each ray");
  } else if (marchIfDense(ctx, info, marchAboveOccupancy.get(), counting, samplesChannel(),
                          statistics)) {
    return;
  }
  const int width = frontier ? nodeWidth.get() : 2;
  if (queueEntries.get() % 4 != 0) {
    throw Error("queueEntries must be a multiple of 4 (the queue is kept in 4-vectors), not " +
                    std::to_string(queueEntries.get()),
                queueEntries.errorContext());
  }

  // The tree on the CPU first: its depth sizes the shader's stacks.
  auto& glctx = ctx.get<gl::Context>();
  // Clipped, the march runs from the first to the last box: boxes hold active bricks only, or
  // the march would start earlier than it needs to.
  const double nodeShare = clipped ? 1.0 : marchNodesAboveOccupancy.get();
  const std::string with = clustering.get() + "/" + traversal.get() + "/" +
                           std::to_string(nodeWidth.get()) + "/" +
                           std::to_string(maxLeafBoxes.get()) + "/" + std::to_string(nodeShare);
  const bool rebuild =
      !nodes_ || builtFor_ != info->identity || builtOn_ != glctx.identity() || with != builtWith_;
  std::vector<bvh::BvhNode> binaryNodes;
  std::vector<bvh::WideChild> wideChildren;
  std::vector<std::uint32_t> cellCodes;
  std::vector<glm::vec4> boxData;
  if (rebuild) {
    const ess::BrickStatistics& bricks = *info->stats;
    bvh::ClusterStatistics cs;
    std::vector<bvh::CellBox> boxes;
    const auto fillStart = std::chrono::steady_clock::now();
    const std::vector<std::uint8_t> clustered =
        nodeShare < 1.0 ? ess::octreeMarchedLeaves(bricks, info->active, nodeShare) : info->active;
    const double fillMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - fillStart)
            .count();
    if (clustering.value() == Clustering::Runs) {
      boxes = bvh::clusterRuns(bricks.gridDims, clustered, &cs);
    } else if (clustering.value() == Clustering::GreedyCubes) {
      boxes = bvh::clusterGreedyCubes(bricks.gridDims, clustered, &cs);
    } else {
      boxes = bvh::boxPerCell(bricks.gridDims, clustered, &cs);
    }
    const auto activeBricks = static_cast<std::size_t>(std::count_if(
        info->active.begin(), info->active.end(), [](std::uint8_t a) { return a != 0; }));
    bvh::Bvh tree;
    int depth = 0;
    std::size_t nodeCount = 0;
    double buildMs = 0.0;
    if (grid) {
      // No tree: the cells name their boxes' bounds, which a code holds up to kMaxBoxSide.
      const auto t0 = std::chrono::steady_clock::now();
      boxes = bvh::splitBoxes(boxes);
      cellCodes = bvh::boxCellCodes(bricks.gridDims, boxes);
      buildMs =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      depth = ess::octreeLayout(bricks.gridDims).levels();
      nodeCount = cellCodes.size();
      tree.boxes = std::move(boxes);
    } else {
      bvh::BvhBuildOptions options;
      options.maxLeafBoxes = std::min(maxLeafBoxes.get(), frontier ? width : 16);
      tree = bvh::buildBvh(boxes, options);
      depth = tree.depth;
      nodeCount = tree.nodes.size();
      buildMs = tree.buildMs;
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (frontier) {
      bvh::WideBvh wide = bvh::collapseBvh(tree, width);
      depth = wide.depth;
      nodeCount = wide.nodeCount();
      wideChildren = std::move(wide.children);
    } else if (!grid) {
      binaryNodes = std::move(tree.nodes);
    }
    const double collapseMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // The tree traversals read the boxes' bounds; the grid's cell codes hold them.
    if (!grid) {
      boxData.reserve(tree.boxes.size() * 2);
      for (const bvh::CellBox& b : tree.boxes) {
        boxData.emplace_back(glm::vec3(b.lo), 0.0f);
        boxData.emplace_back(glm::vec3(b.hi), 0.0f);
      }
    }
    stats_ = {activeBricks, cs.activeCells, tree.boxes.size(),   nodeCount,
              depth,        fillMs + cs.ms, buildMs + collapseMs};
  }

  gl::ShaderDefines defines;
  if (counting) defines["TRAVERSAL_STATISTICS"] = "1";
  if (grid) {
    defines["BVH_GRID"] = "1";
    if (clipped) defines["CLIPPED_MARCH"] = "1";
  } else if (frontier) {
    defines["BVH_WIDTH"] = std::to_string(width);
    defines["BVH_QUEUE"] = std::to_string(queueEntries.get() / 4);
  } else {
    defines["BVH_RESTART"] = "1";
  }
  // A depth-first search pushes at most width - 1 nodes per level (plus the root); rounded up so
  // that trees of similar depth share one shader variant.
  const int stack = (width - 1) * std::max(stats_.depth, 1) + 1;
  defines["BVH_STACK"] = std::to_string((stack + 15) / 16 * 16);
  Dispatch d = prepareDispatch(ctx, "bvh_raycaster.comp", defines, info);

  if (rebuild) {
    // An empty tree still binds valid (unused) buffers.
    static_assert(sizeof(bvh::WideChild) == sizeof(bvh::BvhNode));
    const bvh::BvhNode empty{};
    const void* nodeData = grid       ? static_cast<const void*>(cellCodes.data())
                           : frontier ? static_cast<const void*>(wideChildren.data())
                                      : static_cast<const void*>(binaryNodes.data());
    const std::size_t nodeBytes = grid       ? cellCodes.size() * sizeof(std::uint32_t)
                                  : frontier ? wideChildren.size() * sizeof(bvh::WideChild)
                                             : binaryNodes.size() * sizeof(bvh::BvhNode);
    nodes_ = std::make_shared<gl::Buffer>(std::max(nodeBytes, sizeof empty),
                                          nodeBytes > 0 ? nodeData : &empty);
    // One code per cell, or two texels per node, read with texelFetch.
    nodeTexels_ = std::make_shared<gl::BufferTexture>(nodes_, grid ? GL_R32UI : GL_RGBA32F);
    const glm::vec4 none(0.0f);
    boxes_ = std::make_shared<gl::Buffer>(
        std::max<std::size_t>(boxData.size(), 1) * sizeof(glm::vec4),
        boxData.empty() ? static_cast<const void*>(&none) : boxData.data());
    builtFor_ = info->identity;
    builtOn_ = glctx.identity();
    builtWith_ = with;
    if (ctx.log) {
      // The bricks clustered: the active ones, and those that dense nodes add.
      std::string bricksText = std::to_string(stats_.activeBricks) + " active bricks";
      if (stats_.clusteredBricks > stats_.activeBricks) {
        bricksText += " and " + std::to_string(stats_.clusteredBricks - stats_.activeBricks) +
                      " of dense nodes";
      }
      char buf[240];
      if (grid) {
        std::snprintf(buf, sizeof buf,
                      "BVH: %s -> %zu boxes (%s, %.2f ms), a grid of %zu cell codes, %d levels "
                      "(%.2f ms)",
                      bricksText.c_str(), stats_.boxes, clustering.get().c_str(), stats_.clusterMs,
                      stats_.nodes, stats_.depth, stats_.buildMs);
      } else {
        std::snprintf(buf, sizeof buf,
                      "BVH: %s -> %zu boxes (%s, %.2f ms), %zu nodes of %d, depth %d (%.2f ms)",
                      bricksText.c_str(), stats_.boxes, clustering.get().c_str(), stats_.clusterMs,
                      stats_.nodes, width, stats_.depth, stats_.buildMs);
      }
      ctx.log(buf);
    }
  }
  const gl::Program& program = *d.program;
  program.set("bvhBoxCount", static_cast<int>(stats_.boxes));
  // Under a driver's loop limit the traversal gets what the samples leave; a ray that runs out
  // marches the rest of its segment (never wrong, only slower).
  const double steps = std::floor(loopBudgetLeft() / iterationsPerStep());
  program.set("bvhMaxSteps", steps >= static_cast<double>(1 << 30)
                                 ? (1 << 30)
                                 : std::max(static_cast<int>(steps), kLeastSteps));
  const auto vol = volume.require();
  program.set("gridScale", glm::vec3(glm::dvec3(vol->dimensions()) /
                                     static_cast<double>(info->stats->brickSize)));
  program.set("gridLimit", glm::vec3(info->stats->gridDims) - 1e-3f);
  if (grid) program.set("cellGridDims", info->stats->gridDims);
  nodes_->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_BVH_NODES);
  boxes_->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_BVH_BOXES);
  nodeTexels_->bind(gl::binding::TEX_BVH_NODES);

  finishDispatch(d, counting, statistics);
}

}  // namespace voxflow
