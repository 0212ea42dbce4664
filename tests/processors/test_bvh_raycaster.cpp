// BvhRaycaster against the brute-force VolumeRaycaster on the same entry/exit points and linked
// settings: the boxes cover the active bricks (and, below marchNodesAboveOccupancy 1, the
// octree's dense nodes whole), so the only samples it skips are transparent ones.
#include "bvh/bvh_raycaster.hpp"
#include "octree/octree_raycaster.hpp"

#include <cmath>

#include "gl/gl_test_util.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
using Rig = CasterAgainstBruteForce<BvhRaycaster>;

}  // namespace

class BvhRaycasterTest : public BackendTest {};

TEST_P(BvhRaycasterTest, MatchesBruteForceOnEveryGenerator) {
  double worst = 0.0;
  for (const std::string& gen : io::volumeGeneratorNames()) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 30}, VoxelFormat::U8, 3);
    Rig rig(vol);
    rig.brute->transferFunction.set(sparseTf());
    for (int brick : {4, 8}) {
      for (const char* sampling : {"pool", "dense"}) {
        for (bool shading : {false, true}) {
          for (const char* clustering : {"runs", "greedyCubes", "off"}) {
            if (std::string(clustering) != "runs" && (shading || brick == 8)) continue;
            rig.ess->brickSize.set(brick);
            rig.brute->volumeSampling.set(sampling);
            rig.brute->shading.set(shading);
            rig.caster->clustering.set(clustering);
            const double d = rig.render(*ctx_);
            worst = std::max(worst, d);
            EXPECT_LE(d, 1.0 / 255.0) << gen << " bricks of " << brick << ", " << sampling
                                      << (shading ? ", shaded, " : ", ") << clustering;
            const auto& px = rig.casterImage->image->color();
            EXPECT_TRUE(std::none_of(px.begin(), px.end(), [](float v) { return std::isnan(v); }));
          }
        }
      }
    }
  }
  std::cout << "max |BVH - brute force| over all generators: " << worst * 255.0 << " / 255\n";
}

// Every traversal (the grid's walk too), node width and queue length takes the same boxes in the
// same order: a queue of 4 overflows on these trees (the heat map's node visits show the
// re-descents), and the image still equals brute force's.
TEST_P(BvhRaycasterTest, EveryTraversalWidthAndQueueMatchesBruteForce) {
  double worst = 0.0;
  double visitsShortQueue = 0.0, visitsLongQueue = 0.0;
  for (const std::string& gen : io::volumeGeneratorNames()) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {44, 38, 34}, VoxelFormat::U8, 9);
    Rig rig(vol);
    rig.brute->transferFunction.set(sparseTf());
    rig.ess->brickSize.set(4);
    auto& stats = rig.add<KeepImage>("stats");
    rig.net.connect("caster.statistics", "stats.image");
    rig.caster->traversalStatistics.set(true);
    rig.caster->clustering.set("off");  // one box per brick: the most boxes along a ray
    auto visits = [&] {
      double sum = 0.0;
      const Image& img = *stats.image;
      for (int y = 0; y < img.size().y; ++y) {
        for (int x = 0; x < img.size().x; ++x) sum += img.pixel(x, y).g;
      }
      return sum;
    };
    double d = 0.0;
    for (const char* traversal : {"restart", "grid"}) {
      rig.caster->traversal.set(traversal);
      d = rig.render(*ctx_);
      EXPECT_LE(d, 1.0 / 255.0) << gen << ", " << traversal;
      worst = std::max(worst, d);
    }
    rig.caster->traversal.set("frontier");
    for (int width : {2, 4, 8}) {
      for (int queue : {4, 32}) {
        rig.caster->nodeWidth.set(width);
        rig.caster->queueEntries.set(queue);
        d = rig.render(*ctx_);
        worst = std::max(worst, d);
        EXPECT_LE(d, 1.0 / 255.0) << gen << ", width " << width << ", queue " << queue;
        (queue == 4 ? visitsShortQueue : visitsLongQueue) += visits();
      }
    }
  }
  EXPECT_GT(visitsShortQueue, visitsLongQueue);  // the short queue overflowed and re-descended
  std::cout << "max |BVH - brute force| over traversals: " << worst * 255.0
            << " / 255; node visits with a queue of 4: " << visitsShortQueue
            << ", of 32: " << visitsLongQueue << "\n";
}

TEST_P(BvhRaycasterTest, RejectsAQueueThatIsNotWholeVectors) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U8, 2);
  Rig rig(vol);
  rig.brute->transferFunction.set(sparseTf());
  rig.caster->queueEntries.set(6);
  try {
    rig.render(*ctx_);
    FAIL() << "a queue of 6 entries was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("queueEntries"), std::string::npos) << e.what();
  }
}

TEST_P(BvhRaycasterTest, ClusteringCutsTheBoxesAndTheHeatMapCountsThem) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {64, 64, 64}, VoxelFormat::U8, 7);
  Rig rig(vol);
  rig.brute->transferFunction.set(sparseTf());
  rig.ess->brickSize.set(4);
  auto& stats = rig.add<KeepImage>("stats");
  rig.net.connect("caster.statistics", "stats.image");
  rig.caster->traversalStatistics.set(true);
  double entered[2] = {0, 0};
  std::size_t boxes[2] = {0, 0};
  const char* modes[2] = {"off", "runs"};
  for (int m = 0; m < 2; ++m) {
    rig.caster->clustering.set(modes[m]);
    EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << modes[m];
    boxes[m] = rig.caster->bvhStatistics().boxes;
    const Image& img = *stats.image;
    int hits = 0;
    for (int y = 0; y < img.size().y; ++y) {
      for (int x = 0; x < img.size().x; ++x) {
        const glm::vec4 s = img.pixel(x, y);
        entered[m] += s.r;
        hits += s.r > 0.0f;
        EXPECT_GE(s.g, s.r > 0.0f ? 1.0f : 0.0f);  // a box entered took a node visit
      }
    }
    EXPECT_GT(hits, 0) << modes[m];
  }
  // Off: one box per brick clustered (the active ones and those of dense octree nodes).
  EXPECT_EQ(boxes[0], rig.caster->bvhStatistics().clusteredBricks);
  EXPECT_GE(rig.caster->bvhStatistics().clusteredBricks, rig.caster->bvhStatistics().activeBricks);
  EXPECT_LT(boxes[1], boxes[0] / 2);
  EXPECT_LT(entered[1], entered[0]);  // rays enter fewer, larger boxes
  std::cout << "boxes: " << boxes[0] << " unclustered, " << boxes[1] << " clustered; boxes "
            << "entered over the image " << entered[0] << " -> " << entered[1] << "\n";
  // Off, the statistics port is cleared and the shader variant has no counters.
  rig.caster->traversalStatistics.set(false);
  rig.net.remove("stats");
  rig.render(*ctx_);
  EXPECT_FALSE(rig.caster->statistics.hasData());
}

// Below marchNodesAboveOccupancy 1 the boxes cluster what the octree caster marches at the same
// share (its active bricks and every brick of its dense nodes), so the BVH takes the octree's
// own samples ray by ray, in fewer steps where boxes join nodes; at 1 the boxes hold the active
// bricks only, and fewer samples are taken. Every image equals brute force's.
TEST_P(BvhRaycasterTest, ClustersDenseNodesWholeAsTheOctreeMarchesThem) {
  for (const auto gen : {io::VolumeGenerator::Strands, io::VolumeGenerator::Blob}) {
    auto vol = io::generateVolume(gen, {64, 60, 56}, VoxelFormat::U8, 4);
    Rig rig(vol);
    rig.brute->transferFunction.set(sparseTf());
    rig.ess->brickSize.set(4);
    auto& octree = rig.add<OctreeRaycaster>("octree");
    for (const char* port : {"volume", "entry", "exit"}) {
      rig.net.connect(std::string(port == std::string("volume") ? "source." : "eep.") + port,
                      std::string("octree.") + port);
    }
    rig.net.connect("ess.brickInfo", "octree.brickInfo");
    rig.net.link("eep.camera", "octree.camera");
    for (const char* p : {"transferFunction", "samplingRate", "ertThreshold", "shading",
                          "transferFunctionResolution", "volumeSampling"}) {
      rig.net.link(std::string("brute.") + p, std::string("octree.") + p);
    }
    octree.marchAboveOccupancy.set(1.0);
    auto& octreeStats = rig.add<KeepImage>("octreeStats");
    rig.net.connect("octree.statistics", "octreeStats.image");
    octree.traversalStatistics.set(true);
    auto& stats = rig.add<KeepImage>("stats");
    rig.net.connect("caster.statistics", "stats.image");
    rig.caster->traversalStatistics.set(true);
    auto channelSum = [](const Image& img, int c) {
      double sum = 0.0;
      for (int y = 0; y < img.size().y; ++y)
        for (int x = 0; x < img.size().x; ++x) sum += img.pixel(x, y)[c];
      return sum;
    };
    double exactSamples = 0.0;
    std::size_t exactBoxes = 0;
    for (double share : {1.0, 0.8, 0.5}) {
      rig.caster->marchNodesAboveOccupancy.set(share);
      octree.marchNodesAboveOccupancy.set(share);
      EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << "share " << share;
      const auto& st = rig.caster->bvhStatistics();
      const double samples = channelSum(*stats.image, 2);
      if (share == 1.0) {
        EXPECT_EQ(st.clusteredBricks, st.activeBricks);
        exactSamples = samples;
        exactBoxes = st.boxes;
        continue;
      }
      // The octree's samples, ray by ray (its channel G, the BVH's B).
      int differ = 0;
      for (int y = 0; y < stats.image->size().y; ++y)
        for (int x = 0; x < stats.image->size().x; ++x)
          differ += stats.image->pixel(x, y).b != octreeStats.image->pixel(x, y).g;
      EXPECT_EQ(differ, 0) << "share " << share << ": rays whose samples are not the octree's";
      EXPECT_GE(samples, exactSamples);
      // Boxes join marched nodes, and an empty cell's cube may reach past its node: over the
      // image, never more steps than the octree's.
      EXPECT_LE(channelSum(*stats.image, 1), channelSum(*octreeStats.image, 0))
          << "share " << share;
      if (share == 0.5) {
        EXPECT_GT(st.clusteredBricks, st.activeBricks) << "no node was dense: the test is void";
        EXPECT_LT(st.boxes, exactBoxes);
        EXPECT_GT(samples, exactSamples);
      }
      std::cout << "share " << share << ": " << st.activeBricks << " active bricks, "
                << st.clusteredBricks << " clustered, " << st.boxes << " boxes (" << exactBoxes
                << " exact); samples " << samples << " (" << exactSamples << " exact), steps "
                << channelSum(*stats.image, 1) << " (octree " << channelSum(*octreeStats.image, 0)
                << ")\n";
    }
  }
}

TEST_P(BvhRaycasterTest, FollowsTransferFunctionChangesAndEmptySelections) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {32, 32, 32}, VoxelFormat::U8, 2);
  Rig rig(vol);
  rig.ess->brickSize.set(8);
  rig.brute->transferFunction.set(sparseTf());
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  const std::size_t before = rig.caster->bvhStatistics().activeBricks;
  // A transfer function showing more: more active bricks, a new BVH, still brute force's image.
  rig.brute->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, 0}},
                                                    {0.2, {1, 1, 1, 0}},
                                                    {0.4, {0.8, 0.5, 0.2, 0.3}},
                                                    {1.0, {1, 1, 1, 0.8}}}));
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  EXPECT_GT(rig.caster->bvhStatistics().activeBricks, before);
  // Nothing visible: no boxes, the background only.
  rig.brute->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0}}}));
  EXPECT_EQ(rig.render(*ctx_), 0.0);
  EXPECT_EQ(rig.caster->bvhStatistics().boxes, 0u);
}

TEST_P(BvhRaycasterTest, RendersAQuiltOfViewsLikeBruteForce) {
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {36, 32, 28}, VoxelFormat::U8, 4);
  Rig rig(vol);
  rig.brute->transferFunction.set(sparseTf());
  rig.ess->brickSize.set(4);
  rig.net.remove("eep");
  auto& mv = rig.add<MultiViewEntryExitPoints>("eep");
  rig.net.connect("source.volume", "eep.volume");
  for (const char* rc : {"brute", "caster"}) {
    rig.net.connect("eep.entry", std::string(rc) + ".entry");
    rig.net.connect("eep.exit", std::string(rc) + ".exit");
  }
  LightFieldCamera lf;
  lf.centre.lookFrom = {0.5, 0.4, 2.2};
  lf.cols = 4;
  lf.rows = 2;
  mv.lightFieldCamera.set(lf);
  mv.tileSize.set({20, 24});
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  EXPECT_EQ(rig.casterImage->image->size(), glm::ivec2(80, 48));
}

TEST_P(BvhRaycasterTest, MarchesEverySampleWhereTheBricksAreDense) {
  // The grid walk (the default) marches from the first to the last box of each ray.
  expectOccupancyDrivenMarch<BvhRaycaster>(*ctx_, true);
}

TEST_P(BvhRaycasterTest, RaysJustInsideTheLoopLimitAreWhole) {
  expectWholeRaysAtTheLoopLimitsRate<BvhRaycaster>(*ctx_);
}

// Under a driver's loop limit the traversal gets only what the samples leave: a ray that uses
// up its steps marches the rest of its segment, so it is never cut short. A stand-in limit
// (the driver's own is far above) leaves the BVH its least steps: the image still equals brute
// force's, rays take more samples and visit fewer nodes than with no limit.
TEST_P(BvhRaycasterTest, ARayOutOfTraversalStepsMarchesTheRest) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {64, 64, 64}, VoxelFormat::U8, 5);
  Rig rig(vol);
  rig.brute->transferFunction.set(sparseTf());
  rig.brute->samplingRate.set(1.0);
  rig.ess->brickSize.set(4);
  rig.eep->imageSize.set({32, 32});
  rig.caster->clustering.set("off");  // one box per brick: the most steps along a ray
  rig.caster->queueEntries.set(4);    // a short queue: re-descents, more steps still
  auto& stats = rig.add<KeepImage>("stats");
  rig.net.connect("caster.statistics", "stats.image");
  rig.caster->traversalStatistics.set(true);
  auto totals = [&] {
    glm::dvec3 sum(0.0);  // boxes entered, nodes visited, samples
    const Image& img = *stats.image;
    for (int y = 0; y < img.size().y; ++y) {
      for (int x = 0; x < img.size().x; ++x) sum += glm::dvec3(glm::vec3(img.pixel(x, y)));
    }
    return sum;
  };
  for (const char* traversal : {"frontier", "restart", "grid"}) {
    rig.caster->traversal.set(traversal);
    auto& glctx = ctx_->get<gl::Context>();
    glctx.loopLimitProbe = 0;  // no limit
    rig.caster->invalidate(InvalidationLevel::Output);
    EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << traversal;
    const glm::dvec3 free = totals();
    // RaycasterBase::checkLoopLimit's budget: samples in windows, then the traversal's reserve.
    const double samples = std::ceil(std::sqrt(3.0) * 64.0) + 2.0;
    glctx.loopLimitProbe =
        static_cast<int>(std::ceil(samples * (2.0 + 1.0 / 32.0) + 4.0 +
                                   BvhRaycaster::kLeastSteps * rig.caster->iterationsPerStep()) +
                         1);
    rig.caster->invalidate(InvalidationLevel::Output);  // only the limit changed
    EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << traversal;
    const glm::dvec3 limited = totals();
    glctx.loopLimitProbe = -1;
    EXPECT_LT(limited.y, free.y) << traversal << ": the steps were not cut";
    EXPECT_GT(limited.z, free.z) << traversal << ": no ray marched the rest";
    std::cout << traversal << ": node visits " << free.y << " -> " << limited.y << ", samples "
              << free.z << " -> " << limited.z << "\n";
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(BvhRaycasterTest);
