// OctreeRaycaster against the brute-force VolumeRaycaster at the same sampling rate: both are fed
// by one entry/exit-point pass and linked transfer function, rate, shading and background, so
// the only difference left is the samples the octree skips.
#include <numeric>

#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

using Rig = CasterAgainstBruteForce<OctreeRaycaster>;

}  // namespace

class OctreeRaycasterTest : public BackendTest {};

TEST_P(OctreeRaycasterTest, MatchesBruteForceOnEveryGenerator) {
  double worst = 0.0;
  for (const std::string& gen : io::volumeGeneratorNames()) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 30}, VoxelFormat::U8, 3);
    Rig rig(vol);
    rig.brute->transferFunction.set(sparseTf());
    for (int brick : {4, 8}) {
      for (const char* sampling : {"dense", "pool"}) {
        for (bool shading : {false, true}) {
          rig.ess->brickSize.set(brick);
          rig.brute->volumeSampling.set(sampling);
          rig.brute->shading.set(shading);
          const double d = rig.render(*ctx_);
          worst = std::max(worst, d);
          EXPECT_LE(d, 1.0 / 255.0)
              << gen << " bricks of " << brick << ", " << sampling << (shading ? ", shaded" : "");
          const auto& px = rig.casterImage->image->color();
          EXPECT_TRUE(std::none_of(px.begin(), px.end(), [](float v) { return std::isnan(v); }));
        }
      }
    }
  }
  std::cout << "max |octree - brute force| over all generators: " << worst * 255.0 << " / 255\n";
}

TEST_P(OctreeRaycasterTest, ShadedPoolSamplingHoldsTheNeighboursGradientsRead) {
  // Only active bricks (and, shaded, their neighbours) live in the pool; without the neighbours
  // a gradient at an active brick's face would read a missing brick and shade as unlit. Pool
  // bricks have their own size: finer than the ESS bricks, equal, coarser and not aligned with
  // them, a pool brick is resident wherever it holds voxels of a resident ESS brick.
  double worst = 0.0;
  for (const std::string& gen : {std::string("strands"), std::string("noise")}) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 30}, VoxelFormat::U8, 3);
    Rig rig(vol);
    rig.brute->transferFunction.set(sparseTf());
    rig.brute->shading.set(true);
    rig.ess->brickSize.set(gen == "strands" ? 4 : 8);
    rig.brute->volumeSampling.set("dense");
    rig.render(*ctx_);
    const std::vector<float> dense = rig.casterImage->image->color();
    rig.brute->volumeSampling.set("pool");
    for (int poolBrick : {4, 6, 8, 12}) {
      rig.brute->poolBrickSize.set(poolBrick);
      rig.render(*ctx_);
      const double d = compare(rig.casterImage->image->color(), dense).maxAbs;
      worst = std::max(worst, d);
      // Pool and dense texture filter with 8-bit weights from differently rounded coordinates
      // (docs/accuracy.md): up to about 1.5/255 under this steep transfer function.
      EXPECT_LE(d, 2.0 / 255.0) << gen << ", pool bricks of " << poolBrick;
    }
  }
  std::cout << "max |pool - dense|, shaded, only active bricks and neighbours resident: "
            << worst * 255.0 << " / 255\n";
}

TEST_P(OctreeRaycasterTest, FollowsTransferFunctionChangesWithoutReadingVoxels) {
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {32, 32, 32}, VoxelFormat::U16, 4);
  Rig rig(vol);
  rig.ess->brickSize.set(4);
  const TransferFunction tfs[] = {
      sparseTf(),
      TransferFunction({{0.0, {1, 1, 1, 0}}, {0.2, {1, 0.5, 0, 0.8}}, {0.3, {1, 1, 1, 0}}}),
      TransferFunction({{0.0, {0.3, 0.3, 1, 0.05}}, {1.0, {1, 1, 1, 0.05}}})};
  for (const TransferFunction& tf : tfs) {
    rig.brute->transferFunction.set(tf);
    EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  }
  EXPECT_EQ(rig.ess->voxelPasses(), 1);
}

TEST_P(OctreeRaycasterTest, TraversalStatisticsCountTheWorkSkipped) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {48, 48, 48}, VoxelFormat::U8, 7);
  Rig rig(vol);
  auto& stats = rig.add<KeepImage>("stats");
  rig.net.connect("caster.statistics", "stats.image");
  rig.caster->traversalStatistics.set(true);
  rig.ess->brickSize.set(4);
  auto samplesTaken = [&] {
    const auto& px = stats.image->color();
    double sum = 0.0;
    for (std::size_t i = 1; i < px.size(); i += 4) sum += px[i];
    return sum;
  };
  // Brute force counts its samples too (voxflow bench's samples per second).
  auto& bruteStats = rig.add<KeepImage>("bruteStats");
  rig.net.connect("brute.statistics", "bruteStats.image");
  rig.brute->traversalStatistics.set(true);
  // Everything visible: every brick active, so the octree takes brute force's samples, ray by
  // ray.
  rig.brute->transferFunction.set(
      TransferFunction({{0.0, {1, 1, 1, 0.001}}, {1.0, {1, 1, 1, 0.001}}}));
  rig.brute->ertThreshold.set(1.0);
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  const double all = samplesTaken();
  EXPECT_GT(all, 0.0);
  {
    const auto& octree = stats.image->color();
    const auto& brute = bruteStats.image->color();
    ASSERT_EQ(octree.size(), brute.size());
    for (std::size_t i = 0; i < brute.size(); i += 4) {
      ASSERT_EQ(brute[i], octree[i + 1]) << "pixel " << i / 4;
    }
  }
  // Pixels whose ray misses the volume visit nothing.
  const auto& corner = stats.image->color();
  EXPECT_EQ(corner[0], 0.0f);
  EXPECT_EQ(corner[3], 1.0f);
  // The strands' own transfer function: a fraction of the samples.
  rig.brute->transferFunction.set(sparseTf());
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  const double sparse = samplesTaken();
  EXPECT_LT(sparse, 0.5 * all);
  EXPECT_GT(sparse, 0.0);
  {
    const auto& octree = stats.image->color();
    const auto& brute = bruteStats.image->color();
    for (std::size_t i = 0; i < brute.size(); i += 4) {
      ASSERT_GE(brute[i], octree[i + 1]) << "pixel " << i / 4;  // skipping only ever drops samples
    }
  }
  // Nothing visible: no samples at all, and the background.
  rig.brute->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0}}}));
  EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0);
  EXPECT_EQ(samplesTaken(), 0.0);
  std::cout << "samples taken: all bricks active " << all << ", strands TF " << sparse << "\n";
  // Statistics off: the port carries nothing and a consumer says so.
  rig.caster->traversalStatistics.set(false);
  EXPECT_THROW(rig.render(*ctx_), Error);
}

TEST_P(OctreeRaycasterTest, BrickInfoOfAnotherVolumeIsAnError) {
  Network net;
  auto a = io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U8, 1);
  auto b = io::generateVolume(io::VolumeGenerator::Blob, {20, 16, 16}, VoxelFormat::U8, 1);
  net.add("source", std::make_unique<FixedVolume>(a));
  net.add("other", std::make_unique<FixedVolume>(b));
  net.add("eep", std::make_unique<EntryExitPoints>());
  net.add("ess", std::make_unique<ESSInfoGenerator>());
  net.add("raycaster", std::make_unique<OctreeRaycaster>());
  net.add("keep", std::make_unique<KeepImage>());
  connectRayCastingChain(net);
  net.connect("other.volume", "ess.volume");
  net.connect("ess.brickInfo", "raycaster.brickInfo");
  try {
    Evaluator(net).evaluate(*ctx_);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("volume of another size"), std::string::npos) << e.what();
  }
}

TEST_P(OctreeRaycasterTest, MarchesEverySampleWhereTheBricksAreDense) {
  expectOccupancyDrivenMarch<OctreeRaycaster>(*ctx_, true);
}

// marchNodesAboveOccupancy (with the whole volume's march off): nodes that active bricks mostly
// fill are marched whole. The image stays brute force's on every generator;
// ray by ray the samples lie between the pure traversal's and brute force's, and marching
// whole nodes visits fewer nodes than descending into them.
TEST_P(OctreeRaycasterTest, MarchesDenseNodesWholeAndSkipsTheRest) {
  for (const std::string& gen : io::volumeGeneratorNames()) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 30}, VoxelFormat::U8, 3);
    Rig rig(vol);
    const auto kept = rig.keepStatistics();
    KeepImage& stats = *kept.caster;
    KeepImage& bruteStats = *kept.brute;
    rig.brute->transferFunction.set(sparseTf());
    rig.ess->brickSize.set(4);
    for (const char* sampling : {"dense", "pool"}) {
      rig.brute->volumeSampling.set(sampling);
      rig.caster->marchAboveOccupancy.set(1.0);  // never the whole volume's march
      rig.caster->marchNodesAboveOccupancy.set(1.0);
      ASSERT_LE(rig.render(*ctx_), 1.0 / 255.0) << gen << ", " << sampling;
      const std::vector<float> traversed = stats.image->color();
      const double share = RaycasterBase::activeShare(*rig.ess->brickInfo.data());
      if (!(share > 0.0 && share < 1.0)) continue;  // nothing to choose between
      double visitsTraversed = 0.0, visitsMarched = 0.0, samplesTraversed = 0.0,
             samplesMarched = 0.0;
      for (double threshold : {share, 0.5 * (1.0 + share)}) {
        rig.caster->marchNodesAboveOccupancy.set(threshold);
        EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << gen << ", " << sampling << ", " << threshold;
        EXPECT_EQ(rig.caster->marching(), 0) << gen;
        const auto& marched = stats.image->color();
        const auto& brute = bruteStats.image->color();
        ASSERT_EQ(marched.size(), traversed.size());
        for (std::size_t i = 0; i < brute.size(); i += 4) {
          ASSERT_LE(traversed[i + 1], marched[i + 1]) << gen << " pixel " << i / 4;
          ASSERT_LE(marched[i + 1], brute[i]) << gen << " pixel " << i / 4;
          if (threshold == share) {
            visitsTraversed += traversed[i];
            visitsMarched += marched[i];
            samplesTraversed += traversed[i + 1];
            samplesMarched += marched[i + 1];
          }
        }
      }
      EXPECT_LT(visitsMarched, visitsTraversed) << gen << ", " << sampling;
      EXPECT_GT(samplesMarched, samplesTraversed) << gen << ", " << sampling;
    }
  }
}

TEST_P(OctreeRaycasterTest, RaysJustInsideTheLoopLimitAreWhole) {
  expectWholeRaysAtTheLoopLimitsRate<OctreeRaycaster>(*ctx_);
}

// Dense volumes with point samples march clipped: every sample from the first to the last
// active brick along each ray, found by walking in from both ends. A block of data that fills
// most of the volume, with empty margins of uneven width (and a hole inside): the image is
// brute force's to the bit, no ray takes more samples than brute force's, the margins' samples
// are left out, and the hole's are taken (the full traversal skips them too: fewer samples).
TEST_P(OctreeRaycasterTest, ClippedMarchLeavesOutTheEmptyMarginsOnly) {
  const glm::ivec3 d(40, 36, 32);
  std::vector<std::byte> bytes(static_cast<std::size_t>(d.x) * d.y * d.z, std::byte{0});
  for (int z = 0; z < d.z; ++z) {
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const bool inBlock = x >= 3 && x < 38 && y >= 5 && y < 35 && z >= 2 && z < 29;
        const bool inHole = x >= 12 && x < 28 && y >= 12 && y < 28 && z >= 8 && z < 24;
        const int v = inBlock && !inHole ? 120 + (x * 7 + y * 3 + z * 5) % 100 : 0;
        bytes[(static_cast<std::size_t>(z) * d.y + y) * d.x + x] = std::byte(v);
      }
    }
  }
  auto vol = std::make_shared<Volume>(d, VoxelFormat::U8, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / 40));
  vol->computeRanges();
  Rig rig(vol);
  const auto kept = rig.keepStatistics();
  KeepImage& stats = *kept.caster;
  KeepImage& bruteStats = *kept.brute;
  rig.brute->ertThreshold.set(1.0);
  rig.brute->transferFunction.set(TransferFunction({{0.0, {0, 0, 0, 0}},
                                                    {0.3, {0, 0, 0, 0}},
                                                    {0.5, {1, 0.6, 0.2, 0.01}},
                                                    {1.0, {1, 1, 1, 0.05}}}));
  rig.ess->brickSize.set(4);
  rig.caster->marchAboveOccupancy.set(0.5);
  for (bool shading : {false, true}) {
    rig.brute->shading.set(shading);
    EXPECT_EQ(rig.render(*ctx_), 0.0) << "shading " << shading;
    EXPECT_EQ(rig.caster->marching(), 1);
    const double share = RaycasterBase::activeShare(*rig.ess->brickInfo.data());
    EXPECT_GT(share, 0.5);
    EXPECT_LT(share, 1.0);
    const auto& own = stats.image->color();
    const auto& brute = bruteStats.image->color();
    double ownSamples = 0.0, bruteSamples = 0.0;
    for (std::size_t i = 0; i < brute.size(); i += 4) {
      ASSERT_LE(own[i + 1], brute[i]) << "pixel " << i / 4;
      ownSamples += own[i + 1];
      bruteSamples += brute[i];
    }
    EXPECT_LT(ownSamples, 0.95 * bruteSamples);
    // The full traversal, every inactive brick skipped (no node marched whole).
    rig.caster->marchAboveOccupancy.set(1.0);
    rig.caster->marchNodesAboveOccupancy.set(1.0);
    EXPECT_EQ(rig.render(*ctx_), 0.0) << "shading " << shading;
    EXPECT_EQ(rig.caster->marching(), 0);
    double traversedSamples = 0.0;
    for (std::size_t i = 0; i < own.size(); i += 4) traversedSamples += stats.image->color()[i + 1];
    EXPECT_LT(traversedSamples, ownSamples) << "shading " << shading;
    rig.caster->marchAboveOccupancy.set(0.5);
    rig.caster->marchNodesAboveOccupancy.set(0.8);
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(OctreeRaycasterTest);
