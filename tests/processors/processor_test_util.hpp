#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"
#include "voxflow/gl/volume_texture.hpp"
#include "voxflow/io/volume_generators.hpp"

namespace voxflow::test {

// A source that publishes a given volume (for hand-made test volumes).
class FixedVolume : public Processor {
 public:
  explicit FixedVolume(std::shared_ptr<Volume> v) : v_(std::move(v)) { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"FixedVolume", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override { out.setData(v_); }
  DataOutport<Volume> out{"volume", ""};

 private:
  std::shared_ptr<Volume> v_;
};

// A source that publishes a given image (a host's depth buffer, a hand-made quilt).
class FixedImage : public Processor {
 public:
  explicit FixedImage(std::shared_ptr<Image> i) : image(std::move(i)) { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"FixedImage", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override { out.setData(image); }
  DataOutport<Image> out{"image", ""};
  std::shared_ptr<Image> image;
};

// An evaluation context on one GL backend (created on first use, like the CLI does).
inline std::unique_ptr<EvaluationContext> glEvaluationContext(gl::Backend backend) {
  auto ctx = std::make_unique<EvaluationContext>();
  ctx->provide<gl::Context>([backend] { return gl::Context::create(backend); });
  ctx->provide<gl::ShaderCache>([] { return std::make_shared<gl::ShaderCache>(); });
  return ctx;
}

// A test suite run once per headless backend, with an evaluation context on it.
class BackendTest : public BothBackends {
 protected:
  void SetUp() override { ctx_ = glEvaluationContext(GetParam()); }
  std::unique_ptr<EvaluationContext> ctx_;
};

// Adds an ESSInfoGenerator "ess" with bricks of `brickSize`, fed by "source" and feeding
// `caster`'s brickInfo, its transfer function (and LUT size) following the ray caster's.
inline ESSInfoGenerator& addEssInfoFor(Network& net, const std::string& caster, int brickSize) {
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  ess.brickSize.set(brickSize);
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", caster + ".brickInfo");
  net.link(caster + ".transferFunction", "ess.transferFunction");
  net.link(caster + ".transferFunctionResolution", "ess.transferFunctionResolution");
  return ess;
}

// A sink that keeps the image it is given.
class KeepImage : public Processor {
 public:
  KeepImage() { addPort(in); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepImage", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override { image = in.require(); }
  DataInport<Image> in{"image", ""};
  std::shared_ptr<const Image> image;
};

// A sink that keeps a pair of entry/exit images.
class KeepEntryExit : public Processor {
 public:
  KeepEntryExit() {
    addPort(entry);
    addPort(exit);
  }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepEntryExit", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override {
    entryImage = entry.require();
    exitImage = exit.require();
  }
  DataInport<Image> entry{"entry", ""};
  DataInport<Image> exit{"exit", ""};
  std::shared_ptr<const Image> entryImage, exitImage;
};

// An f32 volume of one value, longest side 1 world unit, value range [0, 1].
inline std::shared_ptr<Volume> constantVolume(glm::ivec3 dims, float value) {
  std::vector<float> f(static_cast<std::size_t>(dims.x) * dims.y * dims.z, value);
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto v = std::make_shared<Volume>(dims, VoxelFormat::F32, std::move(bytes));
  v->setSpacing(glm::dvec3(1.0 / std::max({dims.x, dims.y, dims.z})));
  v->setValueRange({0.0, 1.0});
  return v;
}

// Connects processors named source, eep, raycaster and keep into the usual chain (entry/exit
// points of one view or many).
inline void connectRayCastingPorts(Network& net) {
  net.connect("source.volume", "eep.volume");
  net.connect("source.volume", "raycaster.volume");
  net.connect("eep.entry", "raycaster.entry");
  net.connect("eep.exit", "raycaster.exit");
  net.connect("raycaster.image", "keep.image");
}

// The same chain with the camera linked between (single-view) entry/exit points and ray caster.
inline void connectRayCastingChain(Network& net) {
  connectRayCastingPorts(net);
  net.link("eep.camera", "raycaster.camera");
}

// Only the upper part of the value range is visible: most bricks are inactive (the ESS ray
// casters' tests).
inline TransferFunction sparseTf() {
  return TransferFunction({{0.0, {0.1, 0.2, 0.9, 0.0}},
                           {0.55, {0.2, 0.6, 1.0, 0.0}},
                           {0.7, {1.0, 0.6, 0.2, 0.6}},
                           {1.0, {1.0, 1.0, 0.8, 1.0}}});
}

struct ImageStats {
  double maxAbs = 0.0;
  bool anyNaN = false;
};

inline ImageStats compare(const std::vector<float>& a, const std::vector<double>& b) {
  ImageStats s;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i])) s.anyNaN = true;
    s.maxAbs = std::max(s.maxAbs, std::abs(static_cast<double>(a[i]) - b[i]));
  }
  return s;
}

inline ImageStats compare(const std::vector<float>& a, const std::vector<float>& b) {
  return compare(a, std::vector<double>(b.begin(), b.end()));
}

// source -> eep -> one ray caster "raycaster" -> keep (connectRayCastingChain).
template <class Caster>
struct SingleCasterRig {
  Network net;
  EntryExitPoints* eep;
  Caster* rc;
  KeepImage* keep;
  explicit SingleCasterRig(std::shared_ptr<Volume> v) {
    net.add("source", std::make_unique<FixedVolume>(std::move(v)));
    eep = static_cast<EntryExitPoints*>(&net.add("eep", std::make_unique<EntryExitPoints>()));
    rc = static_cast<Caster*>(&net.add("raycaster", std::make_unique<Caster>()));
    keep = static_cast<KeepImage*>(&net.add("keep", std::make_unique<KeepImage>()));
    connectRayCastingChain(net);
  }
  const std::vector<float>& render(EvaluationContext& ctx) {
    Evaluator(net).evaluate(ctx);
    return keep->image->color();
  }
};

// One entry/exit-point pass feeding the brute-force VolumeRaycaster "brute" and an ESS ray
// caster "caster" with linked transfer function, rate, termination, shading, background, LUT
// size and volume sampling, both fed by one ESSInfoGenerator "ess" (brute force reads the same
// brick pool when volumeSampling is pool): the only difference left is what the caster skips.
template <class Caster>
struct CasterAgainstBruteForce {
  Network net;
  EntryExitPoints* eep;
  ESSInfoGenerator* ess;
  VolumeRaycaster* brute;
  Caster* caster;
  KeepImage* bruteImage;
  KeepImage* casterImage;
  explicit CasterAgainstBruteForce(std::shared_ptr<Volume> v) {
    net.add("source", std::make_unique<FixedVolume>(std::move(v)));
    eep = &add<EntryExitPoints>("eep");
    ess = &add<ESSInfoGenerator>("ess");
    brute = &add<VolumeRaycaster>("brute");
    caster = &add<Caster>("caster");
    bruteImage = &add<KeepImage>("bruteImage");
    casterImage = &add<KeepImage>("casterImage");
    for (const char* to : {"eep", "ess", "brute", "caster"}) {
      net.connect("source.volume", std::string(to) + ".volume");
    }
    for (const char* rc : {"brute", "caster"}) {
      net.connect("eep.entry", std::string(rc) + ".entry");
      net.connect("eep.exit", std::string(rc) + ".exit");
      net.link("eep.camera", std::string(rc) + ".camera");
    }
    net.connect("ess.brickInfo", "caster.brickInfo");
    net.connect("ess.brickInfo", "brute.brickInfo");
    net.connect("brute.image", "bruteImage.image");
    net.connect("caster.image", "casterImage.image");
    brute->volumeSampling.set(caster->volumeSampling.get());
    for (const char* p :
         {"transferFunction", "samplingRate", "ertThreshold", "shading", "background",
          "transferFunctionResolution", "volumeSampling", "classification", "volumePrecision",
          "volumeFilter", "refinement", "poolBrickSize"}) {
      net.link(std::string("brute.") + p, std::string("caster.") + p);
    }
    net.link("brute.transferFunction", "ess.transferFunction");
    net.link("brute.transferFunctionResolution", "ess.transferFunctionResolution");
    // The traversal is what these rigs test: never the occupancy-driven march (which renders
    // through brute force's own shader).
    if constexpr (requires { caster->marchAboveOccupancy; }) caster->marchAboveOccupancy.set(1.0);
    Camera c;
    c.lookFrom = {0.9, 0.6, 1.4};
    eep->camera.set(c);
    eep->imageSize.set({48, 48});
  }
  template <class P>
  P& add(const char* id) {
    return static_cast<P&>(net.add(id, std::make_unique<P>()));
  }
  // Both casters' traversal statistics, on and kept ("stats": the caster's, "bruteStats").
  struct Statistics {
    KeepImage* caster;
    KeepImage* brute;
  };
  Statistics keepStatistics() {
    Statistics s{&add<KeepImage>("stats"), &add<KeepImage>("bruteStats")};
    net.connect("caster.statistics", "stats.image");
    net.connect("brute.statistics", "bruteStats.image");
    caster->traversalStatistics.set(true);
    brute->traversalStatistics.set(true);
    return s;
  }
  // Largest per-channel difference between the two images.
  double render(EvaluationContext& ctx) {
    Evaluator(net).evaluate(ctx);
    return compare(casterImage->image->color(), bruteImage->image->color()).maxAbs;
  }
};

// The occupancy-driven march of an ESS caster (RaycasterBase::marchIfDense): with every brick
// active it renders as brute force does (the same image to the bit, the same samples ray by
// ray, in its own statistics channel); at marchAboveOccupancy 1 it traverses; with a sparse
// transfer function (active bricks below half the voxels) it skips at the default threshold.
// A caster that `walksToClip` (the octree's clipped march) counts its walk's visits in the
// other channels; one that marches through brute force's shader counts nothing there.
template <class Caster>
void expectOccupancyDrivenMarch(EvaluationContext& ctx, bool walksToClip = false) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {40, 36, 28}, VoxelFormat::U8, 7);
  CasterAgainstBruteForce<Caster> rig(vol);
  const auto kept = rig.keepStatistics();
  KeepImage& stats = *kept.caster;
  KeepImage& bruteStats = *kept.brute;
  rig.ess->brickSize.set(8);
  rig.brute->ertThreshold.set(1.0);
  rig.brute->transferFunction.set(
      TransferFunction({{0.0, {1, 0.5, 0.2, 0.002}}, {1.0, {0.2, 0.5, 1, 0.002}}}));
  rig.caster->marchAboveOccupancy.set(0.5);
  EXPECT_EQ(rig.render(ctx), 0.0);
  EXPECT_EQ(rig.caster->marching(), 1);
  EXPECT_EQ(RaycasterBase::activeShare(*rig.ess->brickInfo.data()), 1.0);
  const int channel = rig.caster->samplesChannel();
  {
    const auto& own = stats.image->color();
    const auto& brute = bruteStats.image->color();
    ASSERT_EQ(own.size(), brute.size());
    double samples = 0.0;
    for (std::size_t i = 0; i < brute.size(); i += 4) {
      ASSERT_EQ(own[i + static_cast<std::size_t>(channel)], brute[i]) << "pixel " << i / 4;
      for (int c = 0; c < 3; ++c) {
        if (c != channel && !walksToClip) {
          ASSERT_EQ(own[i + static_cast<std::size_t>(c)], 0.0f);
        }
      }
      samples += brute[i];
    }
    EXPECT_GT(samples, 0.0);
  }
  rig.caster->marchAboveOccupancy.set(1.0);
  EXPECT_LE(rig.render(ctx), 1.0 / 255.0);
  EXPECT_EQ(rig.caster->marching(), 0);
  rig.brute->transferFunction.set(TransferFunction(
      {{0.0, {1, 1, 1, 0}}, {0.8, {1, 0.6, 0.2, 0}}, {1.0, {1.0, 1.0, 0.8, 1.0}}}));
  rig.ess->brickSize.set(4);
  rig.caster->marchAboveOccupancy.set(0.5);
  EXPECT_LE(rig.render(ctx), 1.0 / 255.0);
  const double share = RaycasterBase::activeShare(*rig.ess->brickInfo.data());
  EXPECT_GT(share, 0.0);
  EXPECT_LT(share, 0.5);
  EXPECT_EQ(rig.caster->marching(), 0);
  // Just above the share it skips, just below it marches.
  rig.caster->marchAboveOccupancy.set(share * 0.99);
  EXPECT_LE(rig.render(ctx), 1.0 / 255.0);
  EXPECT_EQ(rig.caster->marching(), 1);
}

// Rays just inside a driver's loop limit are whole. llvmpipe ends a shader after a fixed number
// of loop iterations, counted over all its loops together, so RaycasterBase::checkLoopLimit must
// count every iteration a ray runs (samples, filtering windows, traversal), or a rate it accepts
// would silently drop the end of long rays. The volume is a faint medium with an opaque red slab
// at the rays' far end. At the highest rate the limit's error message suggests (tried until
// accepted), at half of it (the plain loop, just above where filtering windows fit) and just
// below half (windows, which take two iterations a sample), brute force and the caster must
// still show the slab: equal to brute force at an eighth of the highest rate, and to each other.
template <class Caster>
void expectWholeRaysAtTheLoopLimitsRate(EvaluationContext& ctx) {
  const glm::ivec3 d(48, 48, 48);
  std::vector<std::byte> bytes(static_cast<std::size_t>(d.x) * d.y * d.z);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const std::size_t z = i / (static_cast<std::size_t>(d.x) * d.y);
    bytes[i] = z < 8 ? std::byte{255} : std::byte{77};
  }
  auto vol = std::make_shared<Volume>(d, VoxelFormat::U8, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / 48));
  vol->computeRanges();
  CasterAgainstBruteForce<Caster> rig(vol);
  const int limit = gl::loopIterationLimit(ctx.get<gl::Context>());
  if (limit == 0) GTEST_SKIP() << "this driver has no loop limit up to 2^20 iterations";
  rig.eep->imageSize.set({8, 8});
  rig.brute->transferFunction.set(TransferFunction(
      {{0.0, {0, 0, 0, 0}}, {0.3, {0.2, 0.4, 1.0, 0.004}}, {1.0, {1.0, 0.0, 0.0, 1.0}}}));
  double highest = 1000.0;  // the largest the property takes: 83,000 samples a diagonal ray
  bool accepted = false;
  for (int attempt = 0; attempt < 4 && !accepted; ++attempt) {
    rig.brute->samplingRate.set(highest);
    try {
      rig.render(ctx);
      accepted = true;
    } catch (const Error& e) {
      const std::string what = e.what();
      const auto at = what.find("samplingRate <= ");
      ASSERT_NE(at, std::string::npos) << what;
      highest = std::stod(what.substr(at + 16));
      ASSERT_GT(highest, 16.0) << what;
    }
  }
  ASSERT_TRUE(accepted);
  rig.brute->samplingRate.set(highest / 8.0);
  rig.render(ctx);
  const std::vector<float> expected = rig.bruteImage->image->color();
  double red = 0.0;
  for (std::size_t i = 0; i < expected.size(); i += 4) red = std::max(red, double(expected[i]));
  EXPECT_GT(red, 0.5) << "the slab is not in the image";
  for (double rate : {highest, 0.5 * highest, 0.49 * highest}) {
    rig.brute->samplingRate.set(rate);
    rig.render(ctx);
    const std::vector<float>& brute = rig.bruteImage->image->color();
    EXPECT_LE(compare(brute, expected).maxAbs, 2.0 / 255.0)
        << "brute force at samplingRate " << rate << " against " << highest / 8.0;
    EXPECT_LE(compare(rig.casterImage->image->color(), brute).maxAbs, 1.0 / 255.0)
        << "at samplingRate " << rate;
  }
}
}  // namespace voxflow::test
