#include "octree/octree_raycaster.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow {

namespace {
// Enough visits for any ray: each step crosses at least one leaf face (a generous bound).
int maxVisits(const ess::OctreeLayout& layout) {
  const glm::ivec3 g = layout.levelDims.front();
  return (g.x + g.y + g.z + 3) * (2 * layout.levels() + 2);
}

// The fewest visits a walk is given under a driver's loop limit (then it marches the rest of
// the ray).
constexpr int kLeastVisits = 64;
}  // namespace

// kLeastVisits, and the windows they may end.
double OctreeRaycaster::traversalLoopIterations(const Volume&, const ess::BrickInfo*) const {
  return 2.0 * kLeastVisits;
}

const ProcessorInfo& OctreeRaycaster::processorInfo() {
  static const ProcessorInfo info{
      "OctreeRaycaster",
      "Octree Raycaster",
      "raycasting",
      "Empty-space-skipping ray caster (thesis §5.3). An octree over the ESS brick grid holds "
      "one active flag per node (a leaf is a brick; an inner node is active when a child is). "
      "Each ray walks it front to back as a hierarchical DDA: at each step one byte per leaf "
      "names the largest node there that is not descended into; the ray steps over it whole "
      "if it is inactive and marches it if it is an active leaf or a node whose active bricks "
      "hold more than marchNodesAboveOccupancy of its voxels, with the global sample phase t_k = "
      "k * "
      "dt, so its samples are exactly those of "
      "VolumeRaycaster minus samples that cannot contribute, and the images agree. The walk "
      "gathers a window of 32 samples at a time before the ray takes them, so SIMD lanes sample "
      "together. Samples the "
      "dense texture or the brick pool (only active bricks resident). With traversalStatistics, "
      "a second image counts nodes visited, samples and leaves per pixel.",
      false,
      true};
  return info;
}

OctreeRaycaster::OctreeRaycaster()
    : traversalStatistics("traversalStatistics", "Traversal statistics", false,
                          "Also write the statistics image (compiles a shader variant that "
                          "counts; off, the shader carries no counters).",
                          InvalidationLevel::Resources),
      marchAboveOccupancy("marchAboveOccupancy", "March above occupancy", 0.5, 0.0, 1.0,
                          std::string(kMarchAboveOccupancyHelp) +
                              " Point-sampled, the octree marches from the first to the last "
                              "active brick along each ray (a short walk in from either end), "
                              "not through the whole volume.",
                          InvalidationLevel::Output),
      marchNodesAboveOccupancy(
          "marchNodesAboveOccupancy", "March nodes above occupancy", 0.8, 0.0, 1.0,
          "While skipping: an octree node whose active bricks hold more than this share of its "
          "voxels is marched every sample, not descended into (fewer steps, more samples). 1: "
          "only active bricks are marched. The walk costs one fetch a step, so on llvmpipe "
          "0.8 was 10-20% faster than 0.5 on the peer frog and generated volume, the strands and "
          "the blob (docs/performance.md).",
          InvalidationLevel::Output) {
  addPort(brickInfo);
  addPort(statistics);
  addProperty(traversalStatistics);
  addProperty(marchAboveOccupancy);
  addProperty(marchNodesAboveOccupancy);
}

void OctreeRaycaster::process(EvaluationContext& ctx) {
  auto info = brickInfo.require();
  const bool stats = traversalStatistics.get();
  // Dense, point samples march from the first to the last active node along each ray
  // (CLIPPED_MARCH); pre-integrated segments march through brute force's shader, whose
  // segments into and out of skipped space this walk does not follow.
  const bool pointSamples = classification.value() != Classification::PreIntegrated;
  bool clipped = false;
  if (pointSamples) {
    clipped = chooseMarch(ctx, *info, marchAboveOccupancy.get(),
                          "every sample from the first to the last active brick of each ray");
  } else if (marchIfDense(ctx, info, marchAboveOccupancy.get(), stats, samplesChannel(),
                          statistics)) {
    return;
  }
  gl::ShaderDefines defines;
  if (stats) defines["TRAVERSAL_STATISTICS"] = "1";
  if (clipped) defines["CLIPPED_MARCH"] = "1";
  Dispatch d = prepareDispatch(ctx, "octree_raycaster.comp", defines, info);

  auto& glctx = ctx.get<gl::Context>();
  // Clipped, the walk looks for active bricks only: no node is marched whole.
  const double marchShare = clipped ? 1.0 : marchNodesAboveOccupancy.get();
  const std::array<std::uint64_t, 2> key = {info->identity, glctx.identity()};
  if (!nodes_ || key != nodesKey_ || marchShare != nodesMarchShare_) {
    layout_ = ess::octreeLayout(info->stats->gridDims);
    const ess::BrickStatistics& s = *info->stats;
    // One byte per leaf, read with texelFetch: llvmpipe gathers texels faster than it loads
    // storage words lane by lane (docs/performance.md).
    const auto codes = ess::octreeLeafCodes(
        layout_, ess::octreeNodeFlags(layout_, info->active, ess::brickVoxelCounts(s), marchShare));
    nodes_ = std::make_shared<gl::Buffer>(codes.size(), codes.data());
    nodeTexels_ = std::make_shared<gl::BufferTexture>(nodes_, GL_R8UI);
    nodesKey_ = key;
    nodesMarchShare_ = marchShare;
  }
  const gl::Program& program = *d.program;
  program.set("leafGridDims", layout_.levelDims.front());
  // Under a driver's loop limit the walk gets what the samples leave (each visit may also end
  // a window); a ray that runs out marches the rest, which is never wrong, only slower.
  const double budget = std::floor(loopBudgetLeft() / 2.0);
  program.set("octreeMaxVisits", budget < maxVisits(layout_)
                                     ? std::max(static_cast<int>(budget), kLeastVisits)
                                     : maxVisits(layout_));
  const auto vol = volume.require();
  program.set("gridScale", glm::vec3(glm::dvec3(vol->dimensions()) /
                                     static_cast<double>(info->stats->brickSize)));
  nodeTexels_->bind(gl::binding::TEX_OCTREE_NODES);

  finishDispatch(d, stats, statistics);
}

}  // namespace voxflow
