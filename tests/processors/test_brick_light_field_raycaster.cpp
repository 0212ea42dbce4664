// BrickLightFieldRaycaster (LFDVR) against the brute-force ray caster on the same multi-view
// entry points: the bricks partition brute force's samples, so with early termination off the
// quilts agree to float rounding.
#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "sources/volume_sequence_source.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

struct Rig {
  Network net;
  MultiViewEntryExitPoints* eep;
  ESSInfoGenerator* ess;
  VolumeRaycaster* brute;
  BrickLightFieldRaycaster* lfdvr;
  KeepImage* bruteImage;
  KeepImage* lfdvrImage;
  explicit Rig(std::shared_ptr<Volume> v) {
    net.add("source", std::make_unique<FixedVolume>(std::move(v)));
    eep = &add<MultiViewEntryExitPoints>("eep");
    ess = &add<ESSInfoGenerator>("ess");
    brute = &add<VolumeRaycaster>("brute");
    lfdvr = &add<BrickLightFieldRaycaster>("lfdvr");
    bruteImage = &add<KeepImage>("bruteImage");
    lfdvrImage = &add<KeepImage>("lfdvrImage");
    for (const char* to : {"eep", "ess", "brute", "lfdvr"}) {
      net.connect("source.volume", std::string(to) + ".volume");
    }
    for (const char* rc : {"brute", "lfdvr"}) {
      net.connect("eep.entry", std::string(rc) + ".entry");
      net.connect("eep.exit", std::string(rc) + ".exit");
    }
    net.connect("ess.brickInfo", "lfdvr.brickInfo");
    net.connect("brute.image", "bruteImage.image");
    net.connect("lfdvr.image", "lfdvrImage.image");
    for (const char* p : {"transferFunction", "samplingRate", "ertThreshold", "shading",
                          "background", "transferFunctionResolution", "volumeSampling"}) {
      net.link(std::string("brute.") + p, std::string("lfdvr.") + p);
    }
    net.link("brute.transferFunction", "ess.transferFunction");
    net.link("brute.transferFunctionResolution", "ess.transferFunctionResolution");
    brute->ertThreshold.set(1.0);  // early termination acts per sub-buffer in LFDVR
    brute->transferFunction.set(TransferFunction({{0.0, {0.1, 0.2, 0.9, 0.0}},
                                                  {0.4, {0.2, 0.6, 1.0, 0.0}},
                                                  {0.7, {1.0, 0.6, 0.2, 0.5}},
                                                  {1.0, {1.0, 1.0, 0.8, 0.9}}}));
  }
  template <class P>
  P& add(const char* id) {
    return static_cast<P&>(net.add(id, std::make_unique<P>()));
  }
  double render(EvaluationContext& ctx) {
    Evaluator(net).evaluate(ctx);
    return compare(lfdvrImage->image->color(), bruteImage->image->color()).maxAbs;
  }
};

LightFieldCamera lightField(int cols, int rows, bool inside) {
  LightFieldCamera lf;
  lf.centre.lookFrom = inside ? glm::dvec3(0.1, 0.05, 0.15) : glm::dvec3(0.6, 0.4, 2.0);
  lf.centre.fovY = inside ? 70.0 : 32.0;
  lf.cols = cols;
  lf.rows = rows;
  lf.parallax = rows > 1 && cols == rows ? Parallax::Full : Parallax::Horizontal;
  lf.viewCone = inside ? 10.0 : 30.0;
  if (inside) lf.focalDistance = 0.3;
  return lf;
}

}  // namespace

class BrickLightFieldRaycasterTest : public BackendTest {};

TEST_P(BrickLightFieldRaycasterTest, MatchesMultiViewBruteForce) {
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {40, 36, 32}, VoxelFormat::U8, 5);
  Rig rig(vol);
  double worst = 0.0;
  const glm::ivec2 views[] = {{1, 1}, {2, 2}, {4, 4}, {8, 6}, {16, 16}};
  for (const glm::ivec2 n : views) {
    for (bool inside : {false, true}) {
      rig.eep->lightFieldCamera.set(lightField(n.x, n.y, inside));
      const int tile = n.x >= 8 ? 6 : 14;
      rig.eep->tileSize.set({tile, tile + 2});
      for (int brick : {8, 16, 32, 128}) {
        rig.ess->brickSize.set(brick);
        const double d = rig.render(*ctx_);
        worst = std::max(worst, d);
        EXPECT_LE(d, 1.0 / 255.0) << n.x << "x" << n.y << " views, bricks of " << brick
                                  << (inside ? ", eyes inside" : "");
      }
    }
  }
  // Through the pool, unshaded and shaded, its bricks the ESS bricks' size, a multiple of it (a
  // brick pass then looks its pool brick up once) and neither.
  rig.eep->lightFieldCamera.set(lightField(4, 4, false));
  rig.ess->brickSize.set(8);
  rig.brute->volumeSampling.set("pool");
  rig.net.link("brute.poolBrickSize", "lfdvr.poolBrickSize");
  rig.net.connect("ess.brickInfo", "brute.brickInfo");
  for (bool shaded : {false, true}) {
    for (int poolBrick : {8, 16, 12}) {
      rig.brute->shading.set(shaded);
      rig.brute->poolBrickSize.set(poolBrick);
      const double d = rig.render(*ctx_);
      EXPECT_LE(d, 1.0 / 255.0) << "pool bricks of " << poolBrick << (shaded ? ", shaded" : "");
      worst = std::max(worst, d);
    }
  }
  // Every pass plan gives each pixel its bricks front to back: by view (the default; one
  // sub-buffer per view here), by brick (more sub-buffers) and one brick per pass.
  rig.brute->volumeSampling.set("dense");
  rig.brute->shading.set(false);
  for (const char* plan : {"byBrick", "oneBrickEach", "byView"}) {
    rig.lfdvr->passPlan.set(plan);
    for (const glm::ivec2 n : {glm::ivec2(4, 4), glm::ivec2(16, 16)}) {
      rig.eep->lightFieldCamera.set(lightField(n.x, n.y, false));
      rig.eep->tileSize.set({n.x >= 8 ? 6 : 14, n.x >= 8 ? 8 : 16});
      const double d = rig.render(*ctx_);
      worst = std::max(worst, d);
      EXPECT_LE(d, 1.0 / 255.0) << "pass plan " << plan << ", " << n.x << "x" << n.y << " views";
    }
  }
  rig.eep->lightFieldCamera.set(lightField(4, 4, false));
  rig.eep->tileSize.set({14, 16});
  rig.render(*ctx_);
  const auto& st = rig.lfdvr->statistics();
  EXPECT_EQ(st.views, 16);
  EXPECT_GT(st.activeBricks, 0u);
  EXPECT_LE(st.subBuffers, st.brickProjections);
  std::cout << "max |LFDVR - brute force| " << worst * 255.0
            << "/255; 4x4 views, bricks of 8: " << st.activeBricks << " active, "
            << st.subBuffers / 16.0 << " sub-buffers and " << st.brickProjections / 16.0
            << " bricks per view\n";
}

// Early termination acts per sub-buffer (a later sub-buffer cannot know what lies in front of
// it): with ertThreshold t below 1 both casters stop a ray's samples once its opacity passes t,
// brute force for the whole ray and LFDVR for each sub-buffer, so LFDVR's picture holds at most
// 1 - t more light than brute force's at the same t. Passes by brick at many views and small
// bricks give several sub-buffers per pixel; passes by view with one sub-buffer per view stop
// where brute force stops.
TEST_P(BrickLightFieldRaycasterTest, EarlyTerminationAddsAtMostWhatTheThresholdLeaves) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {40, 36, 32}, VoxelFormat::U8, 2);
  Rig rig(vol);
  rig.brute->transferFunction.set(TransferFunction(
      {{0.0, {0.9, 0.3, 0.2, 0.0}}, {0.2, {0.2, 0.8, 0.3, 0.6}}, {1.0, {0.3, 0.4, 1.0, 0.95}}}));
  rig.ess->brickSize.set(8);
  double worst = 0.0, worstOneBuffer = 0.0;
  for (const char* plan : {"byBrick", "byView"}) {
    rig.lfdvr->passPlan.set(plan);
    for (const glm::ivec2 n : {glm::ivec2(1, 1), glm::ivec2(4, 4)}) {
      rig.eep->lightFieldCamera.set(lightField(n.x, n.y, false));
      rig.eep->tileSize.set({20, 18});
      for (double t : {0.9, 0.99}) {
        rig.brute->ertThreshold.set(t);  // linked: both casters
        const double d = rig.render(*ctx_);
        const auto& st = rig.lfdvr->statistics();
        if (std::string(plan) == "byBrick") {
          worst = std::max(worst, d);
          EXPECT_LE(d, (1.0 - t) + 1.0 / 255.0) << n.x << "x" << n.y << " views, threshold " << t;
          EXPECT_GT(st.subBuffers, static_cast<std::size_t>(st.views))
              << "one sub-buffer per view: the test is void";
        } else {
          worstOneBuffer = std::max(worstOneBuffer, d);
          EXPECT_EQ(st.subBuffers, static_cast<std::size_t>(st.views));
          EXPECT_LE(d, 1e-5) << n.x << "x" << n.y << " views, threshold " << t;
        }
      }
    }
  }
  std::cout << "largest |LFDVR - brute force| with early termination: " << worst * 255.0
            << "/255 by brick, " << worstOneBuffer * 255.0 << "/255 by view\n";
}

// A frame whose bricks, volume, views and settings are the last frame's reuses its schedule and
// job lists; any of them changed, the frame schedules anew, and every image equals brute force's.
TEST_P(BrickLightFieldRaycasterTest, AFrameLikeTheLastReusesItsScheduleAndOnlyThen) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {40, 36, 32}, VoxelFormat::U8, 3);
  Rig rig(vol);
  rig.ess->brickSize.set(8);
  rig.eep->lightFieldCamera.set(lightField(4, 4, false));
  rig.eep->tileSize.set({18, 16});
  auto renderAndCheck = [&](bool reused, const char* what) {
    rig.lfdvr->invalidate(InvalidationLevel::Output);
    EXPECT_LE(rig.render(*ctx_), 1.0 / 255.0) << what;
    EXPECT_EQ(rig.lfdvr->statistics().scheduleReused, reused) << what;
  };
  renderAndCheck(false, "the first frame");
  const std::vector<float> first = rig.lfdvrImage->image->color();
  renderAndCheck(true, "the same frame again");
  EXPECT_EQ(rig.lfdvrImage->image->color(), first);
  LightFieldCamera moved = lightField(4, 4, false);
  moved.centre.lookFrom.x += 0.05;
  rig.eep->lightFieldCamera.set(moved);
  renderAndCheck(false, "a moved camera");
  renderAndCheck(true, "the moved camera again");
  rig.lfdvr->subBufferGrowth.set(4.0);
  renderAndCheck(false, "another sub-buffer growth");
  std::vector<TFPoint> points = rig.brute->transferFunction.get().points();
  points[2].color.a = 0.8;
  rig.brute->transferFunction.set(TransferFunction(points));  // new brick info (linked to ESS)
  renderAndCheck(false, "another transfer function");
}

TEST_P(BrickLightFieldRaycasterTest, RendersASingleViewFromEntryExitPoints) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U8, 1);
  Network net;
  net.add("source", std::make_unique<FixedVolume>(vol));
  auto& eep = static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
  net.add("ess", std::make_unique<ESSInfoGenerator>());
  net.add("raycaster", std::make_unique<BrickLightFieldRaycaster>());
  net.add("keep", std::make_unique<KeepImage>());
  connectRayCastingChain(net);
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", "raycaster.brickInfo");
  eep.imageSize.set({16, 16});
  // A single view from EntryExitPoints works (its images carry a 1x1 layout), and equals the
  // brute-force ray caster with early termination off.
  auto& rc = static_cast<BrickLightFieldRaycaster&>(net.get("raycaster"));
  rc.ertThreshold.set(1.0);
  Evaluator(net).evaluate(*ctx_);
  const std::vector<float> lfdvr = static_cast<KeepImage&>(net.get("keep")).image->color();
  EXPECT_EQ(rc.statistics().views, 1);
  net.remove("raycaster");
  net.add("raycaster", std::make_unique<VolumeRaycaster>());
  net.connect("source.volume", "raycaster.volume");
  net.connect("eep.entry", "raycaster.entry");
  net.connect("eep.exit", "raycaster.exit");
  net.connect("raycaster.image", "keep.image");
  static_cast<VolumeRaycaster&>(net.get("raycaster")).ertThreshold.set(1.0);
  Evaluator(net).evaluate(*ctx_);
  EXPECT_LE(compare(lfdvr, static_cast<KeepImage&>(net.get("keep")).image->color()).maxAbs,
            1.0 / 255.0);
}

namespace {
// A sequence source feeding multi-view entry points, ESS info and LFDVR through the pool.
struct SequenceRig {
  Network net;
  VolumeSequenceSource* source;
  BrickLightFieldRaycaster* lfdvr;
  KeepImage* keep;
  // `gradients`: where shaded samples take their gradients from (the pool's gradient slots, or
  // differences on the fly).
  explicit SequenceRig(bool shaded, const char* gradients = "precomputed") {
    source = &add<VolumeSequenceSource>("source");
    auto& eep = add<MultiViewEntryExitPoints>("eep");
    lfdvr = &add<BrickLightFieldRaycaster>("raycaster");
    keep = &add<KeepImage>("keep");
    connectRayCastingPorts(net);
    addEssInfoFor(net, "raycaster", 8);
    source->dimensions.set(glm::ivec3(64));
    source->frameCount.set(24);
    eep.lightFieldCamera.set(lightField(2, 2, false));
    eep.tileSize.set({24, 20});
    lfdvr->volumeSampling.set("pool");
    lfdvr->poolBrickSize.set(8);  // the ESS bricks: streaming at their granularity
    lfdvr->shading.set(shaded);
    lfdvr->gradients.set(gradients);
    lfdvr->transferFunction.set(TransferFunction({{0.0, {0.1, 0.2, 0.9, 0.0}},
                                                  {0.3, {0.2, 0.6, 1.0, 0.0}},
                                                  {0.6, {1.0, 0.6, 0.2, 0.4}},
                                                  {1.0, {1.0, 1.0, 0.8, 0.9}}}));
  }
  template <class P>
  P& add(const char* id) {
    return static_cast<P&>(net.add(id, std::make_unique<P>()));
  }
  std::vector<float> render(EvaluationContext& ctx, int frame) {
    source->frame.set(frame);
    Evaluator(net).evaluate(ctx);
    return keep->image->color();
  }
};
}  // namespace

// The streaming path (one network stepping through the frames: the next frame prefetched on a
// background thread, only changed and newly resident bricks streamed into the pool) gives the
// same frames as rendering each frame from scratch.
TEST_P(BrickLightFieldRaycasterTest, StreamedSequenceEqualsFramesRenderedFromScratch) {
  for (const char* mode : {"unshaded", "precomputed", "onTheFly"}) {
    const bool shaded = mode[0] != 'u';
    const char* gradients = shaded ? mode : "precomputed";
    SequenceRig streamed(shaded, gradients);
    std::size_t uploaded = 0, resident = 0;
    int streamedFrames = 0;
    std::vector<float> previous;
    for (int f = 0; f < 6; ++f) {
      const std::vector<float> a = streamed.render(*ctx_, f);
      const auto& st = streamed.lfdvr->statistics();
      if (f > 0) {
        streamedFrames += st.streamed;
        if (st.streamed) {
          uploaded += st.uploadedBricks;
          resident += st.residentBricks;
        }
      }
      if (f > 1) {
        // The pipeline: the frame was produced, its ESS info computed and its brick schedule
        // made while the previous frame rendered.
        EXPECT_TRUE(streamed.source->lastFrameWasPrefetched()) << f;
        EXPECT_TRUE(st.scheduledAhead) << f;
      }
      SequenceRig fresh(shaded, gradients);
      fresh.source->prefetch.set(false);
      const std::vector<float> b = fresh.render(*ctx_, f);
      EXPECT_FALSE(fresh.lfdvr->statistics().streamed);
      // Equal up to the pool's filter-weight rounding (bricks sit in other slots); a stale
      // brick would show as a frame-to-frame difference, which is far larger.
      EXPECT_LE(compare(a, b).maxAbs, 1.0 / 255.0) << "frame " << f << ", " << mode;
      if (!previous.empty()) {
        EXPECT_GT(compare(previous, b).maxAbs, 8.0 / 255.0) << f;
      }
      previous = b;
    }
    EXPECT_EQ(static_cast<ESSInfoGenerator&>(streamed.net.get("ess")).lookaheadHits(), 4);
    // Streaming stops only when the growing blob outgrows the pool's slots (then it is rebuilt
    // with room to spare).
    EXPECT_GE(streamedFrames, 3) << mode;
    std::cout << mode << ": " << uploaded << " bricks streamed for " << resident
              << " resident brick-frames (frames 1-5)\n";
    // Shaded with gradients on the fly, the pool also holds the active bricks' empty
    // neighbours, which never change; the gradient slots need no neighbours.
    if (std::string(mode) == "onTheFly") {
      EXPECT_LT(uploaded, resident / 2);
    }
    EXPECT_LE(uploaded, resident);

    // A transfer function that shows more: no voxel changed, so only the newly resident bricks
    // are streamed, and the frame equals one rendered from scratch.
    const std::size_t before = streamed.lfdvr->statistics().residentBricks;
    const TransferFunction wider({{0.0, {0.1, 0.2, 0.9, 0.0}},
                                  {0.1, {0.2, 0.6, 1.0, 0.0}},
                                  {0.6, {1.0, 0.6, 0.2, 0.4}},
                                  {1.0, {1.0, 1.0, 0.8, 0.9}}});
    streamed.lfdvr->transferFunction.set(wider);
    const std::vector<float> a = streamed.render(*ctx_, 5);
    const auto& st = streamed.lfdvr->statistics();
    ASSERT_TRUE(st.streamed);
    EXPECT_GT(st.residentBricks, before);
    EXPECT_EQ(st.uploadedBricks, st.residentBricks - before);
    SequenceRig fresh(shaded, gradients);
    fresh.lfdvr->transferFunction.set(wider);
    EXPECT_LE(compare(a, fresh.render(*ctx_, 5)).maxAbs, 1.0 / 255.0);
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(BrickLightFieldRaycasterTest);
