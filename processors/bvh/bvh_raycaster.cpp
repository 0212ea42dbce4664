#include "bvh/bvh_raycaster.hpp"

#include <cstdio>

#include "voxflow/core/evaluator.hpp"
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
      "active bricks of brickInfo are clustered into disjoint boxes (run merging by default, or "
      "the thesis's greedy cubes, or one box per brick), a binned-SAH BVH is built over them on "
      "the CPU, and each ray asks it for the next box after the distance reached, marches that "
      "box with the global sample phase and continues from its exit; so it takes brute force's "
      "own samples minus those in inactive bricks. The BVH is rebuilt whenever the brick info "
      "changes (a new transfer function or volume). Samples through the brick pool by default.",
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
      maxLeafBoxes("maxLeafBoxes", "Boxes per BVH leaf", 2, 1, 16,
                   "At most this many boxes in a BVH leaf."),
      traversalStatistics("traversalStatistics", "Traversal statistics", false,
                          "Also write the statistics image, a heat map of boxes entered per ray "
                          "(compiles a shader variant that counts).",
                          InvalidationLevel::Resources) {
  volumeSampling.setDefault("pool");
  addPort(brickInfo);
  addPort(statistics);
  addProperty(clustering);
  addProperty(maxLeafBoxes);
  addProperty(traversalStatistics);
}

void BvhRaycaster::process(EvaluationContext& ctx) {
  auto info = brickInfo.require();
  const bool counting = traversalStatistics.get();
  gl::ShaderDefines defines;
  if (counting) defines["TRAVERSAL_STATISTICS"] = "1";
  Dispatch d = prepareDispatch(ctx, "bvh_raycaster.comp", defines, info);

  auto& glctx = ctx.get<gl::Context>();
  const std::string with = clustering.get() + "/" + std::to_string(maxLeafBoxes.get());
  const bool sameInfo = builtFor_ == info->identity;
  const bool sameContext = builtOn_ == glctx.identity();
  if (!nodes_ || !sameInfo || !sameContext || with != builtWith_) {
    const ess::BrickStatistics& grid = *info->stats;
    bvh::ClusterStatistics cs;
    std::vector<bvh::CellBox> boxes;
    if (clustering.value() == Clustering::Runs) {
      boxes = bvh::clusterRuns(grid.gridDims, info->active, &cs);
    } else if (clustering.value() == Clustering::GreedyCubes) {
      boxes = bvh::clusterGreedyCubes(grid.gridDims, info->active, &cs);
    } else {
      boxes = bvh::boxPerCell(grid.gridDims, info->active, &cs);
    }
    bvh::BvhBuildOptions options;
    options.maxLeafBoxes = maxLeafBoxes.get();
    const bvh::Bvh tree = bvh::buildBvh(boxes, options);
    std::vector<glm::vec4> boxData;
    boxData.reserve(tree.boxes.size() * 2);
    for (const bvh::CellBox& b : tree.boxes) {
      boxData.emplace_back(glm::vec3(b.lo), 0.0f);
      boxData.emplace_back(glm::vec3(b.hi), 0.0f);
    }
    // An empty tree still binds valid (unused) buffers.
    const bvh::BvhNode empty{};
    nodes_ = std::make_shared<gl::Buffer>(
        std::max<std::size_t>(tree.nodes.size(), 1) * sizeof(bvh::BvhNode),
        tree.nodes.empty() ? static_cast<const void*>(&empty) : tree.nodes.data());
    const glm::vec4 none(0.0f);
    boxes_ = std::make_shared<gl::Buffer>(
        std::max<std::size_t>(boxData.size(), 1) * sizeof(glm::vec4),
        boxData.empty() ? static_cast<const void*>(&none) : boxData.data());
    stats_ = {cs.activeCells, tree.boxes.size(), tree.nodes.size(), tree.depth,
              cs.ms,          tree.buildMs};
    builtFor_ = info->identity;
    builtOn_ = glctx.identity();
    builtWith_ = with;
    if (ctx.log) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "BVH: %zu active bricks -> %zu boxes (%s, %.2f ms), %zu nodes, depth %d "
                    "(%.2f ms)",
                    stats_.activeBricks, stats_.boxes, clustering.get().c_str(), stats_.clusterMs,
                    stats_.nodes, stats_.depth, stats_.buildMs);
      ctx.log(buf);
    }
  }
  const gl::Program& program = *d.program;
  program.set("bvhBoxCount", static_cast<int>(stats_.boxes));
  const auto vol = volume.require();
  program.set("gridScale", glm::vec3(glm::dvec3(vol->dimensions()) /
                                     static_cast<double>(info->stats->brickSize)));
  program.set("gridLimit", glm::vec3(info->stats->gridDims) - 1e-3f);
  nodes_->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_BVH_NODES);
  boxes_->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_BVH_BOXES);

  std::shared_ptr<gl::Texture> statsTex;
  if (counting) {
    statsTex =
        std::make_shared<gl::Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(d.size, 1), GL_NEAREST);
    statsTex->bindImage(gl::binding::IMG_STATISTICS, GL_WRITE_ONLY);
  }
  finishDispatch(d);
  if (counting) {
    statistics.setData(gl::imageFromTexture(statsTex, PixelFormat::RGBA32F));
  } else {
    statistics.clear();
  }
}

}  // namespace voxflow
