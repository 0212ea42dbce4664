// Sort-last rendering in pieces, one process standing in for every rank in turn (no transport):
// the ray casters render only their piece's samples, and the partial images composited in
// visibility order must give the one-process picture, with every sample taken exactly once
// (docs/distributed.md). tests/distributed/mpi_run.sh checks the same over MPI.
#include <gtest/gtest.h>
#if __has_include(<nanovdb/NanoVDB.h>)
#include <nanovdb/util/IO.h>
#include <nanovdb/util/Primitives.h>
#endif

#include <cstring>
#include <functional>
#include <optional>

#include "bvh/bvh_raycaster.hpp"
#include "ess/ess_info_generator.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "reader_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::test {
namespace {

// Plays rank `rank` of `ranks`: keeps what the ray caster hands over instead of sending it.
class CollectingRender : public distributed::DistributedRender {
 public:
  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }
  std::shared_ptr<Image> composite(const distributed::PartialImage& p) override {
    Kept k;
    k.like = p;
    k.partition.emplace(*p.partition);
    kept.push_back(std::move(k));
    return nullptr;
  }
  struct Kept {
    distributed::PartialImage like;
    std::optional<distributed::KdPartition> partition;
  };
  std::vector<Kept> kept;
  int rank_ = 0, ranks_ = 1;
  void resetStatistics() { stats_ = {}; }
};

// source -> eep -> (ess) -> caster -> keep, with the caster's sample counts kept too.
template <class Caster>
struct PieceRig {
  Network net;
  EntryExitPoints* eep;
  ESSInfoGenerator* ess;
  Caster* caster;
  KeepImage* image;
  KeepImage* samples;
  PieceRig(std::shared_ptr<Volume> v, const std::function<void(PieceRig&)>& setup) {
    net.add("source", std::make_unique<FixedVolume>(std::move(v)));
    eep = &add<EntryExitPoints>("eep");
    caster = &add<Caster>("raycaster");
    image = &add<KeepImage>("keep");
    samples = &add<KeepImage>("samples");
    connectRayCastingChain(net);
    ess = &addEssInfoFor(net, "raycaster", 8);
    net.connect("raycaster.statistics", "samples.image");
    caster->countingProperty().set(true);
    if constexpr (requires { caster->marchAboveOccupancy; }) caster->marchAboveOccupancy.set(1.0);
    caster->background.set(glm::dvec4(0.1, 0.2, 0.3, 1.0));
    caster->ertThreshold.set(1.0);
    Camera c;
    c.lookFrom = {0.9, 0.6, 1.4};
    eep->camera.set(c);
    eep->imageSize.set({48, 40});
    setup(*this);
  }
  int samplesChannel() const { return caster->samplesChannel(); }
  template <class P>
  P& add(const char* id) {
    return static_cast<P&>(net.add(id, std::make_unique<P>()));
  }
};

struct Outcome {
  double maxAbs = 0.0;
  bool anyNaN = false;
  int contributingRanks = 0;         // ranks whose partial is not all transparent
  double sampleMismatch = 0.0;       // the largest difference of a ray's sample count
  long long largestVolumeBytes = 0;  // the most GPU volume storage of a rank
  long long largestFileBytes = 0;    // the most voxel bytes a rank read on demand
};

// The light-field caster over a quilt of views (no sample counts: it has none).
struct LightFieldRig {
  Network net;
  MultiViewEntryExitPoints* eep;
  ESSInfoGenerator* ess;
  BrickLightFieldRaycaster* caster;
  KeepImage* image;
  KeepImage* samples = nullptr;
  LightFieldRig(std::shared_ptr<Volume> v, const std::function<void(LightFieldRig&)>& setup) {
    net.add("source", std::make_unique<FixedVolume>(std::move(v)));
    eep = &add<MultiViewEntryExitPoints>("eep");
    caster = &add<BrickLightFieldRaycaster>("raycaster");
    image = &add<KeepImage>("keep");
    net.connect("source.volume", "eep.volume");
    net.connect("source.volume", "raycaster.volume");
    net.connect("eep.entry", "raycaster.entry");
    net.connect("eep.exit", "raycaster.exit");
    net.connect("raycaster.image", "keep.image");
    ess = &addEssInfoFor(net, "raycaster", 8);
    caster->background.set(glm::dvec4(0.1, 0.2, 0.3, 1.0));
    caster->ertThreshold.set(1.0);
    caster->transferFunction.set(sparseTf());
    LightFieldCamera lf;
    lf.centre.lookFrom = {0.6, 0.4, 2.0};
    lf.centre.fovY = 32.0;
    lf.cols = 3;
    lf.rows = 2;
    lf.parallax = Parallax::Horizontal;
    lf.viewCone = 30.0;
    eep->lightFieldCamera.set(lf);
    eep->tileSize.set({20, 18});
    setup(*this);
  }
  int samplesChannel() const { return 0; }
  template <class P>
  P& add(const char* id) {
    return static_cast<P&>(net.add(id, std::make_unique<P>()));
  }
};

// Every rig (the one process's and each rank's) gets its own volume from `volumeFor` where it
// is given (a volume read on demand, whose reads are each rank's own), else `vol`.
template <class Rig>
std::vector<Outcome> renderInPieces(
    std::shared_ptr<Volume> vol, const std::function<void(Rig&)>& setup,
    std::vector<int> rankCounts = {1, 2, 3, 4},
    const std::function<std::shared_ptr<Volume>()>& volumeFor = {}) {
  const auto volumeOfRig = [&] { return volumeFor ? volumeFor() : vol; };
  // One context at a time: the one-process picture first, then the ranks.
  std::vector<float> picture, samples;
  int channel = 0;
  {
    auto single = glEvaluationContext(gl::Backend::Egl);
    Rig whole(volumeOfRig(), setup);
    Evaluator(whole.net).evaluate(*single);
    picture = whole.image->image->color();
    if (whole.samples) samples = whole.samples->image->color();
    channel = whole.samplesChannel();
  }
  auto pieces = glEvaluationContext(gl::Backend::Egl);
  auto ranks = std::make_shared<CollectingRender>();
  pieces->provideInstance<distributed::DistributedRender>(ranks);
  std::vector<Outcome> out;
  for (int n : rankCounts) {
    ranks->kept.clear();
    ranks->ranks_ = n;
    std::vector<float> sampleSum(samples.size(), 0.0f);
    long long largest = 0, largestRead = 0;
    for (int r = 0; r < n; ++r) {
      ranks->rank_ = r;
      ranks->resetStatistics();
      const auto rankVolume = volumeOfRig();
      Rig rig(rankVolume, setup);
      Evaluator(rig.net).evaluate(*pieces);
      largest = std::max(largest, ranks->statistics().volumeBytes);
      largestRead = std::max(largestRead, static_cast<long long>(rankVolume->bytesReadOnDemand()));
      if (!rig.samples) continue;
      const auto& s = rig.samples->image->color();
      for (std::size_t i = 0; i < s.size(); i += 4) {
        sampleSum[i] += s[i + static_cast<std::size_t>(channel)];
      }
    }
    Outcome o;
    o.largestVolumeBytes = largest;
    o.largestFileBytes = largestRead;
    EXPECT_EQ(static_cast<int>(ranks->kept.size()), n);
    std::vector<std::vector<float>> partials;
    for (const auto& k : ranks->kept) {
      partials.push_back(k.like.rgba);
      bool any = false;
      for (float x : k.like.rgba) any = any || x != 0.0f;
      o.contributingRanks += any ? 1 : 0;
    }
    distributed::PartialImage like = ranks->kept.front().like;
    like.partition = &*ranks->kept.front().partition;
    const auto composited = distributed::compositeAll(partials, like)->color();
    const ImageStats st = compare(composited, picture);
    o.maxAbs = st.maxAbs;
    o.anyNaN = st.anyNaN;
    // A ray that became opaque (1 in float) stops at the total in one process and at each
    // rank's own opacity in pieces: its samples are not compared.
    like.background = glm::vec4(0.0f);
    const auto opacity = distributed::compositeAll(partials, like)->color();
    for (std::size_t i = 0; i < samples.size(); i += 4) {
      if (opacity[i + 3] >= 0.999f) continue;
      o.sampleMismatch = std::max(
          o.sampleMismatch, static_cast<double>(std::abs(
                                sampleSum[i] - samples[i + static_cast<std::size_t>(channel)])));
    }
    out.push_back(o);
  }
  return out;
}

// Equal to the one-process picture in float (compositing reorders a few roundings), every
// sample taken by exactly one rank, and the work really split.
void expectExact(const std::vector<Outcome>& outcomes, const std::string& what,
                 double tolerance = 2.0e-5) {
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    const Outcome& o = outcomes[i];
    const int n = static_cast<int>(i) + 1;
    EXPECT_LE(o.maxAbs, tolerance) << what << ", " << n << " ranks";
    EXPECT_FALSE(o.anyNaN) << what;
    EXPECT_EQ(o.sampleMismatch, 0.0) << what << ", " << n << " ranks";
    if (n > 1) {
      EXPECT_GE(o.contributingRanks, 2) << what << ", " << n << " ranks";
    }
  }
}

std::shared_ptr<Volume> strands() {
  return io::generateVolume(io::VolumeGenerator::Strands, {40, 36, 28}, VoxelFormat::U8, 7);
}

void orthographic(EntryExitPoints& eep) {
  Camera c = eep.camera.get();
  c.projection = Projection::Orthographic;
  eep.camera.set(c);
}
void inside(EntryExitPoints& eep) {
  Camera c;
  c.lookFrom = {0.05, 0.02, 0.08};
  c.lookTo = {-0.4, -0.3, -0.5};
  c.fovY = 70.0;
  eep.camera.set(c);
}
// Along -z through the voxel planes at one sample per voxel: samples fall on the pieces' faces.
void axisAligned(EntryExitPoints& eep) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.lookFrom = {0.0, 0.0, 2.0};
  eep.camera.set(c);
}

TEST(SortLast, BruteForcePiecesCompositeToTheWholePicture) {
  using Rig = PieceRig<VolumeRaycaster>;
  expectExact(renderInPieces<PieceRig<VolumeRaycaster>>(strands(), [](Rig&) {}), "perspective");
  expectExact(
      renderInPieces<PieceRig<VolumeRaycaster>>(strands(),
                                                [](Rig& r) {
                                                  r.caster->shading.set(true);
                                                  r.caster->transferFunction.set(sparseTf());
                                                  orthographic(*r.eep);
                                                }),
      "shaded, orthographic, sparse");
  expectExact(
      renderInPieces<PieceRig<VolumeRaycaster>>(strands(),
                                                [](Rig& r) {
                                                  r.caster->classification.set("preintegrated");
                                                  inside(*r.eep);
                                                }),
      "pre-integrated, camera inside");
  expectExact(renderInPieces<PieceRig<VolumeRaycaster>>(strands(),
                                                        [](Rig& r) {
                                                          r.caster->samplingRate.set(1.0);
                                                          axisAligned(*r.eep);
                                                        }),
              "samples on the faces");
}

TEST(SortLast, OctreePiecesCompositeToTheWholePicture) {
  using Rig = PieceRig<OctreeRaycaster>;
  expectExact(renderInPieces<PieceRig<OctreeRaycaster>>(
                  strands(), [](Rig& r) { r.caster->transferFunction.set(sparseTf()); }),
              "sparse");
  expectExact(
      renderInPieces<PieceRig<OctreeRaycaster>>(strands(),
                                                [](Rig& r) {
                                                  r.caster->transferFunction.set(sparseTf());
                                                  r.caster->shading.set(true);
                                                  inside(*r.eep);
                                                }),
      "shaded, camera inside");
  expectExact(
      renderInPieces<PieceRig<OctreeRaycaster>>(strands(),
                                                [](Rig& r) {
                                                  r.caster->transferFunction.set(sparseTf());
                                                  r.caster->classification.set("preintegrated");
                                                  orthographic(*r.eep);
                                                }),
      "pre-integrated, orthographic");
  expectExact(renderInPieces<PieceRig<OctreeRaycaster>>(strands(),
                                                        [](Rig& r) {
                                                          r.caster->marchAboveOccupancy.set(0.0);
                                                          r.caster->samplingRate.set(1.0);
                                                          axisAligned(*r.eep);
                                                        }),
              "clipped march, samples on the faces");
}

TEST(SortLast, BvhPiecesCompositeToTheWholePicture) {
  using Rig = PieceRig<BvhRaycaster>;
  expectExact(renderInPieces<PieceRig<BvhRaycaster>>(
                  strands(), [](Rig& r) { r.caster->transferFunction.set(sparseTf()); }),
              "sparse");
  expectExact(
      renderInPieces<PieceRig<BvhRaycaster>>(strands(),
                                             [](Rig& r) {
                                               r.caster->transferFunction.set(sparseTf());
                                               r.caster->classification.set("preintegrated");
                                               r.caster->shading.set(true);
                                               inside(*r.eep);
                                             }),
      "pre-integrated, shaded, camera inside");
  // Few, small boxes: seams mostly in empty space, with boxes ending before a piece begins.
  expectExact(renderInPieces<PieceRig<BvhRaycaster>>(
                  strands(),
                  [](Rig& r) {
                    r.caster->transferFunction.set(TransferFunction({{0.0, {0.2, 0.4, 1.0, 0.0}},
                                                                     {0.8, {0.2, 0.4, 1.0, 0.0}},
                                                                     {0.9, {1.0, 0.6, 0.2, 0.3}},
                                                                     {1.0, {1.0, 1.0, 0.8, 0.3}}}));
                    r.caster->classification.set("preintegrated");
                  }),
              "pre-integrated, sparse boxes");
}

TEST(SortLast, ThroughTheBrickPoolEachRankHoldsOnlyTheBricksNearItsPiece) {
  // Shaded and pre-integrated read a little beyond the piece: still the one-process picture,
  // from a pool that shrinks as the ranks grow. Its bricks sit elsewhere in a smaller atlas, and
  // texture filtering rounds its weights to 8 bits of the position in the atlas, so values move
  // by a few 1e-5 (the samples are the same ones: their counts are compared exactly).
  constexpr double kAtlasRounding = 2.0e-4;
  using Rig = PieceRig<OctreeRaycaster>;
  for (const char* classification : {"pointwise", "preintegrated"}) {
    const auto outcomes = renderInPieces<PieceRig<OctreeRaycaster>>(strands(), [&](Rig& r) {
      r.caster->volumeSampling.set("pool");
      r.caster->poolBrickSize.set(8);
      r.caster->shading.set(true);
      r.caster->classification.set(classification);
    });
    expectExact(outcomes, std::string("pool, shaded, ") + classification, kAtlasRounding);
    EXPECT_LT(outcomes[3].largestVolumeBytes, outcomes[0].largestVolumeBytes * 3 / 4)
        << classification;
  }
  const auto brute =
      renderInPieces<PieceRig<VolumeRaycaster>>(strands(), [](PieceRig<VolumeRaycaster>& r) {
        r.caster->volumeSampling.set("pool");
        r.caster->poolBrickSize.set(8);
        inside(*r.eep);
      });
  expectExact(brute, "brute force, pool, camera inside", kAtlasRounding);
  EXPECT_LT(brute[3].largestVolumeBytes, brute[0].largestVolumeBytes * 3 / 4);
}

TEST(SortLast, DenseTexturesHoldOnlyThePiecesVoxels) {
  // The dense texture of a rank holds its piece's voxels and their apron, in the whole volume's
  // texel layout: the picture stays, the storage shrinks with the ranks.
  const auto outcomes = renderInPieces<PieceRig<VolumeRaycaster>>(
      strands(), [](PieceRig<VolumeRaycaster>& r) { r.caster->shading.set(true); });
  expectExact(outcomes, "dense, shaded");
  EXPECT_LT(outcomes[3].largestVolumeBytes, outcomes[0].largestVolumeBytes * 3 / 4);
}

std::shared_ptr<Volume> largeStrands() {
  return io::generateVolume(io::VolumeGenerator::Strands, {96, 80, 64}, VoxelFormat::U8, 7);
}

// `volume` as a raw NRRD `name` in a scratch folder.
std::filesystem::path writeRaw(const Volume& volume, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "voxflow_sort_last";
  std::filesystem::create_directories(dir);
  io::writeNrrdVolume(volume, dir / name, false);
  return dir / name;
}

// `file` read on demand, with the block ranges every rank holds once the ranks merged theirs.
std::shared_ptr<Volume> readOnDemandWithRanges(const std::filesystem::path& file) {
  io::ReadOptions options;
  options.onDemand = true;
  auto v = io::readVolume(file, options);
  io::applySummary(*v, io::summariseBlockLayers(*v, 8, 0, 1 << 20));
  return v;
}

TEST(SortLast, RanksReadOnlyTheirPiecesOfAFileReadOnDemand) {
  // A raw NRRD read on demand, with the block ranges every rank would hold after merging: the
  // ESS casters, dense and through the pool, render the one-process picture, and each rank
  // reads from the file only the voxels its piece needs.
  // Larger than strands(): a piece's apron and the pool's whole bricks stay small beside it.
  const auto volume = largeStrands();
  const auto file = writeRaw(*volume, "strands_raw.nrrd");
  const auto onDemand = [&] {
    auto v = readOnDemandWithRanges(file);
    EXPECT_TRUE(v->readsOnDemand());
    return v;
  };
  const long long wholeBytes = static_cast<long long>(volume->byteSize());
  const auto summaryBytes = static_cast<long long>(onDemand()->bytesReadOnDemand());
  for (const char* sampling : {"dense", "pool"}) {
    const auto octree = renderInPieces<PieceRig<OctreeRaycaster>>(
        nullptr,
        [&](PieceRig<OctreeRaycaster>& r) {
          r.caster->volumeSampling.set(sampling);
          r.caster->poolBrickSize.set(8);
          r.caster->shading.set(true);
          r.caster->transferFunction.set(sparseTf());
        },
        {1, 2, 4}, onDemand);
    // The pool's atlas moves texture filtering's 8-bit weights (as above; shaded, its larger
    // atlas here moves them up to 4e-4, a tenth of an 8-bit level). A voxel not read would
    // cost a whole sample's colour.
    const double tolerance = std::string(sampling) == "pool" ? 1.0e-3 : 2.0e-5;
    expectExact({octree[0], octree[1]}, std::string("octree on demand, ") + sampling, tolerance);
    EXPECT_LE(octree[2].maxAbs, tolerance) << sampling;
    EXPECT_EQ(octree[2].sampleMismatch, 0.0) << sampling;
    EXPECT_LT(octree[2].largestFileBytes - summaryBytes, wholeBytes / 2)
        << sampling << ": a rank of 4 read its piece and more ("
        << octree[1].largestFileBytes - summaryBytes << " on 2 ranks)";
  }
  const auto bvh = renderInPieces<PieceRig<BvhRaycaster>>(
      nullptr, [](PieceRig<BvhRaycaster>& r) { r.caster->classification.set("preintegrated"); },
      {1, 3}, onDemand);
  EXPECT_LE(bvh[1].maxAbs, 2.0e-5);
  EXPECT_EQ(bvh[1].sampleMismatch, 0.0);
}

#if __has_include(<nanovdb/NanoVDB.h>)
TEST(SortLast, RanksReadOnlyTheLeavesOfTheirPiecesOfANanoVdbGrid) {
  // A sparse grid read on demand: each rank reads the nodes and, of the leaves, only those its
  // share of the ranges and its piece meet; the octree, shaded, renders the one-process picture.
  auto handle = nanovdb::createFogVolumeSphere<float>(26.0f, nanovdb::Vec3f(0.0f), 1.0, 3.0);
  const auto dir = std::filesystem::temp_directory_path() / "voxflow_sort_last";
  std::filesystem::create_directories(dir);
  const auto file = dir / "fog_sphere.nvdb";
  nanovdb::io::writeGrid(file.string(), handle, nanovdb::io::Codec::NONE);
  const auto onDemand = [&] {
    auto v = readOnDemandWithRanges(file);
    EXPECT_TRUE(v->readsOnDemand());
    return v;
  };
  const auto summaryBytes = static_cast<long long>(onDemand()->bytesReadOnDemand());
  const auto octree = renderInPieces<PieceRig<OctreeRaycaster>>(
      nullptr,
      [&](PieceRig<OctreeRaycaster>& r) {
        r.caster->shading.set(true);
        r.caster->transferFunction.set(sparseTf());
      },
      {1, 2, 4}, onDemand);
  expectExact({octree[0], octree[1]}, "octree on a NanoVDB grid read by leaves", 2.0e-5);
  EXPECT_LE(octree[2].maxAbs, 2.0e-5);
  EXPECT_EQ(octree[2].sampleMismatch, 0.0);
  EXPECT_GT(octree[2].largestFileBytes, summaryBytes) << "the piece's leaves were not read";
  EXPECT_LT(octree[2].largestFileBytes - summaryBytes, summaryBytes / 2)
      << "a rank of 4 read its piece's leaves and more ("
      << octree[1].largestFileBytes - summaryBytes << " on 2 ranks)";
}
#endif

TEST(SortLast, APieceBeyondTheMemoryBudgetIsAnErrorNamingTheRank) {
  // A budget between a quarter's piece and the whole volume: one rank's piece (the whole) is
  // refused with a message naming the rank and the remedy, four ranks' pieces fit.
  const auto file = writeRaw(*largeStrands(), "strands_budget.nrrd");
  const auto onDemand = [&] { return readOnDemandWithRanges(file); };
  // The volume holds 480 KiB, and as 16-bit texels 960 KiB more; a quarter with its apron
  // about a third of that.
  BudgetScope budget(700 * 1024);
  auto ctx = glEvaluationContext(gl::Backend::Egl);
  auto ranks = std::make_shared<CollectingRender>();
  ctx->provideInstance<distributed::DistributedRender>(ranks);
  const auto setup = [](PieceRig<OctreeRaycaster>&) {};
  {
    PieceRig<OctreeRaycaster> rig(onDemand(), setup);
    const std::string message = errorMessage([&] { Evaluator(rig.net).evaluate(*ctx); });
    EXPECT_NE(message.find("rank 0 of 1: its piece's 96 x 80 x 64 voxels"), std::string::npos)
        << message;
    EXPECT_NE(message.find("more ranks make smaller pieces"), std::string::npos) << message;
    EXPECT_NE(message.find("memory budget"), std::string::npos) << message;
  }
  ranks->ranks_ = 4;
  for (int r = 0; r < 4; ++r) {
    ranks->rank_ = r;
    PieceRig<OctreeRaycaster> rig(onDemand(), setup);
    EXPECT_NO_THROW(Evaluator(rig.net).evaluate(*ctx)) << "rank " << r << " of 4";
  }
}

TEST(SortLast, EarlyTerminationCostsAtMostTheLightLeftBehind) {
  // Each rank stops its own rays; one process stops at the total. What one process leaves out
  // behind the stopping sample weighs at most 1 - threshold.
  const double threshold = 0.95;
  const auto outcomes =
      renderInPieces<PieceRig<VolumeRaycaster>>(strands(), [&](PieceRig<VolumeRaycaster>& r) {
        r.caster->ertThreshold.set(threshold);
        r.caster->transferFunction.set(TransferFunction(
            {{0.0, {0.2, 0.4, 1.0, 0.0}}, {0.3, {1.0, 0.5, 0.2, 0.8}}, {1.0, {1, 1, 1, 1.0}}}));
      });
  for (const Outcome& o : outcomes) {
    EXPECT_LE(o.maxAbs, 1.0 - threshold + 1.0e-5);
    EXPECT_FALSE(o.anyNaN);
  }
}

TEST(SortLast, RanksWithNothingToRenderAddNothing) {
  // Data in one corner brick only: three of four ranks' pieces hold no active brick.
  const glm::ivec3 dims(48, 40, 32);
  std::vector<float> f(static_cast<std::size_t>(dims.x) * dims.y * dims.z, 0.0f);
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) f[static_cast<std::size_t>((z * 40 + y) * 48 + x)] = 0.8f;
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto vol = std::make_shared<Volume>(dims, VoxelFormat::F32, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / 48.0));
  vol->setValueRange({0.0, 1.0});
  expectExact(
      renderInPieces<PieceRig<OctreeRaycaster>>(
          vol, [](PieceRig<OctreeRaycaster>& r) { r.caster->transferFunction.set(sparseTf()); },
          {1}),
      "one rank");
  const auto four = renderInPieces<PieceRig<OctreeRaycaster>>(
      vol, [](PieceRig<OctreeRaycaster>& r) { r.caster->transferFunction.set(sparseTf()); }, {4});
  EXPECT_LE(four[0].maxAbs, 2.0e-5);
  EXPECT_EQ(four[0].sampleMismatch, 0.0);
  EXPECT_EQ(four[0].contributingRanks, 1);  // the corner brick's rank alone
}

TEST(SortLast, LightFieldBricksCompositeToTheWholeQuilt) {
  // Each rank runs the passes of its own bricks, every view at once; the quilt's views each
  // take their own order of the pieces.
  expectExact(renderInPieces<LightFieldRig>(strands(), [](LightFieldRig&) {}), "6 views");
  expectExact(renderInPieces<LightFieldRig>(strands(),
                                            [](LightFieldRig& r) {
                                              r.caster->shading.set(true);
                                              r.caster->volumeSampling.set("pool");
                                              r.caster->poolBrickSize.set(8);
                                            }),
              "6 views, shaded, pool", 2.0e-4);
  // Pre-integrated, a pass also takes the stretches into the inactive bricks after its own,
  // which one process gives the same brick (the active flags are the whole volume's).
  expectExact(renderInPieces<LightFieldRig>(strands(),
                                            [](LightFieldRig& r) {
                                              r.caster->classification.set("preintegrated");
                                              r.caster->shading.set(true);
                                            }),
              "6 views, pre-integrated, shaded");
  expectExact(renderInPieces<LightFieldRig>(strands(),
                                            [](LightFieldRig& r) {
                                              r.caster->transferFunction.set(
                                                  TransferFunction({{0.0, {0.2, 0.4, 1.0, 0.0}},
                                                                    {0.8, {0.2, 0.4, 1.0, 0.0}},
                                                                    {0.9, {1.0, 0.6, 0.2, 0.3}},
                                                                    {1.0, {1.0, 1.0, 0.8, 0.3}}}));
                                              r.caster->classification.set("preintegrated");
                                            }),
              "6 views, pre-integrated, sparse");
}

}  // namespace
}  // namespace voxflow::test
