#include <cstring>
#include <iostream>
#include <limits>

#include "gl/gl_test_util.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/volume_texture.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

using Rig = SingleCasterRig<VolumeRaycaster>;

Camera orbitCamera() {
  Camera c;
  c.lookFrom = {0.9, 0.6, 1.4};
  return c;
}

}  // namespace

class VolumeRaycasterTest : public BackendTest {};

TEST_P(VolumeRaycasterTest, MatchesTheCpuReference) {
  // Every generator, both projections, with and without shading.
  double worst[2] = {0.0, 0.0};  // unshaded, shaded
  for (const std::string& gen : io::volumeGeneratorNames()) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {24, 20, 16}, VoxelFormat::U8, 2);
    for (bool ortho : {false, true}) {
      for (bool shading : {false, true}) {
        Rig rig(vol);
        Camera cam = orbitCamera();
        if (ortho) cam.projection = Projection::Orthographic;
        rig.eep->camera.set(cam);
        rig.eep->imageSize.set({40, 32});
        rig.rc->shading.set(shading);
        const auto& px = rig.render(*ctx_);
        // The reference at the ray caster's own sampling rate and early termination: what is
        // left is the GPU's arithmetic and filtering precision.
        const RenderDescription scene = rig.rc->renderDescription();
        const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
        const ImageStats st = compare(px, ref);
        worst[shading] = std::max(worst[shading], st.maxAbs);
        EXPECT_FALSE(st.anyNaN);
        // Shading differentiates trilinear samples; GPU filtering weights have 8 fractional bits
        // (llvmpipe, like most GPUs), and central differences amplify that rounding.
        EXPECT_LE(st.maxAbs, (shading ? 5.0 : 1.5) / 255.0)
            << gen << (ortho ? " orthographic" : " perspective") << (shading ? " shaded" : "");
      }
    }
  }
  std::cout << "max |GL - CPU reference|: unshaded " << worst[0] * 255.0 << " / 255, shaded "
            << worst[1] * 255.0 << " / 255\n";
}

TEST_P(VolumeRaycasterTest, NearestSamplingMatchesTheCpuReferenceToo) {
  // Label-like data: a few distinct values, a transfer function with narrow windows. The
  // reference samples the voxel each sample falls in, as the GL sampler does.
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {20, 18, 14}, VoxelFormat::U8, 3);
  auto* v = vol->mutableData();
  for (std::size_t i = 0; i < vol->byteSize(); ++i) {
    v[i] = std::byte{static_cast<unsigned char>((std::to_integer<int>(v[i]) / 64) * 64)};
  }
  vol->computeRanges();
  for (bool shading : {false, true}) {
    Rig rig(vol);
    rig.eep->camera.set(orbitCamera());
    rig.eep->imageSize.set({40, 32});
    rig.rc->volumeFilter.set("nearest");
    rig.rc->shading.set(shading);
    rig.rc->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, 0}},
                                                   {0.3, {1, 1, 1, 0}},
                                                   {0.33, {1, 0.5, 0.2, 0.6}},
                                                   {0.36, {1, 1, 1, 0}},
                                                   {0.97, {1, 1, 1, 0}},
                                                   {1.0, {0.3, 0.6, 1, 0.4}}}));
    const auto& px = rig.render(*ctx_);
    const RenderDescription scene = rig.rc->renderDescription();
    ASSERT_TRUE(scene.nearestSampling);
    const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
    const ImageStats st = compare(px, ref);
    EXPECT_GT(*std::max_element(ref.begin(), ref.end()), 0.1);  // something is drawn
    EXPECT_LE(st.maxAbs, (shading ? 5.0 : 1.5) / 255.0) << (shading ? "shaded" : "unshaded");
  }
}

TEST_P(VolumeRaycasterTest, HomogeneousSlabMatchesTheClosedForm) {
  // A constant medium seen head-on by an orthographic camera: alpha = 1 - exp(-sigma * L).
  auto vol = constantVolume({8, 8, 8}, 1.0f);
  Rig rig(vol);
  Camera cam;
  cam.projection = Projection::Orthographic;
  cam.lookFrom = {0, 0, 3};
  cam.orthoHeight = 0.5;  // the whole view sees the box's front face
  rig.eep->camera.set(cam);
  rig.eep->imageSize.set({8, 8});
  const double a = 0.05;  // opacity per voxel length
  rig.rc->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, a}}, {1.0, {1, 1, 1, a}}}));
  rig.rc->samplingRate.set(16.0);
  rig.rc->ertThreshold.set(1.0);
  rig.rc->background.set(glm::dvec4(0.0));
  const auto& px = rig.render(*ctx_);
  const double sigma = -std::log(1 - a) / vol->referenceLength();
  const double expected = 1 - std::exp(-sigma * 1.0);  // L = box depth = 1
  const double dt = vol->referenceLength() / 16.0;
  for (std::size_t i = 0; i < px.size(); i += 4) {
    // The quadrature has one more or one fewer step of dt at most.
    EXPECT_NEAR(px[i + 3], expected, sigma * dt * 1.01);
  }
}

TEST_P(VolumeRaycasterTest, StiffMediaAndExtremeStepsStayBounded) {
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {16, 16, 16}, VoxelFormat::U16, 1);
  Rig rig(vol);
  rig.eep->camera.set(orbitCamera());
  rig.eep->imageSize.set({24, 24});
  for (double alpha : {1.0, 0.999999, 1e-6}) {
    for (double rate : {0.01, 1.0, 100.0}) {
      rig.rc->transferFunction.set(
          TransferFunction({{0.0, {1, 0.5, 0.2, alpha}}, {1.0, {0.2, 0.5, 1, alpha}}}));
      rig.rc->samplingRate.set(rate);
      rig.rc->background.set(glm::dvec4(0.0));
      const auto& px = rig.render(*ctx_);
      for (float v : px) {
        ASSERT_FALSE(std::isnan(v)) << "alpha " << alpha << " rate " << rate;
        ASSERT_GE(v, 0.0f);
        ASSERT_LE(v, 1.0f + 1e-5f);
      }
      if (alpha == 1.0 && rate >= 1.0) {
        // Fully opaque medium: every ray that hits the volume is opaque.
        const float centre = px[(12 * 24 + 12) * 4 + 3];
        EXPECT_FLOAT_EQ(centre, 1.0f);
      }
    }
  }
}

TEST_P(VolumeRaycasterTest, SamplingLoopAloneMatchesItsCppTwin) {
  // The peak loop of `voxflow bench --peak` and its C++ SIMD twin do the same work: the same
  // samples (count and colours) for 8-, 16-bit and float volumes, anisotropic spacing and a
  // row of rays that is no whole number of SIMD groups.
  using Stage = RaycasterBase::LoopStage;
  for (VoxelFormat format : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::F32}) {
    auto vol = io::generateVolume(io::VolumeGenerator::Blob, {21, 18, 13}, format, 5);
    vol->setSpacing({0.05, 0.04, 0.09});
    Rig rig(vol);
    rig.eep->camera.set(orbitCamera());
    rig.eep->imageSize.set({37, 29});
    rig.rc->samplingRate.set(1.7);
    rig.rc->transferFunction.set(TransferFunction({{0.0, {0.2, 0.4, 1, 0}},
                                                   {0.35, {1, 0.5, 0.2, 0.3}},
                                                   {0.6, {0.1, 1, 0.3, 0.0}},
                                                   {1.0, {1, 1, 1, 0.9}}}));
    rig.render(*ctx_);
    std::shared_ptr<Image> gl, cpu;
    const auto rate = rig.rc->measureSamplingLoop(*ctx_, Stage::Sample, 1, &gl);
    ASSERT_TRUE(rig.rc->cpuLoopCovers());
    std::string isa;
    const auto cpuRate = rig.rc->measureCpuSamplingLoop(1, &cpu, &isa);
    const double dt = vol->referenceLength() / 1.7;
    const double depth = 13 * 0.09;
    EXPECT_EQ(rate.samples, 37.0 * 29.0 * std::floor(depth / dt));
    EXPECT_EQ(cpuRate.samples, rate.samples);
    EXPECT_GT(rate.ms, 0.0);
    EXPECT_GT(cpuRate.samplesPerSecond(), 0.0);
    const ImageStats st = compare(gl->color(), cpu->color());
    EXPECT_FALSE(st.anyNaN);
    EXPECT_GT(*std::max_element(cpu->color().begin(), cpu->color().end()), 0.05);
    EXPECT_LE(st.maxAbs, 2e-4) << toString(format) << " (" << isa << ")";
    // The cut-short stages take as many samples.
    EXPECT_EQ(rig.rc->measureSamplingLoop(*ctx_, Stage::Fetch, 1).samples, rate.samples);
    EXPECT_EQ(rig.rc->measureSamplingLoop(*ctx_, Stage::Classify, 1).samples, rate.samples);
  }
  // What the C++ loop does not model, it refuses.
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {8, 8, 8}, VoxelFormat::U8, 1);
  Rig rig(vol);
  rig.eep->imageSize.set({8, 8});
  rig.rc->shading.set(true);
  rig.render(*ctx_);
  EXPECT_FALSE(rig.rc->cpuLoopCovers());
  EXPECT_THROW(rig.rc->measureCpuSamplingLoop(1), Error);
  EXPECT_GT(rig.rc->measureSamplingLoop(*ctx_, Stage::Sample, 1).samples, 0.0);
}

TEST_P(VolumeRaycasterTest, PrecomputedGradientsShadeAsTheSamplesDo) {
  // The voxels' central differences, interpolated, against the six samples per shaded sample,
  // and both against the CPU reference: every generator, 8-bit, 16-bit and float voxels,
  // anisotropic spacing, an eye close enough that rays cross the outer half voxel at grazing
  // angles. The cached texture shows which path ran.
  double worst = 0.0, worstPool = 0.0;
  for (const std::string& gen : io::volumeGeneratorNames()) {
    for (VoxelFormat format : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::F32}) {
      auto vol = io::generateVolume(io::volumeGeneratorFromString(gen), {22, 19, 15}, format, 4);
      vol->setSpacing({0.05, 0.06, 0.08});
      std::vector<float> images[2];
      for (const char* g : {"precomputed", "onTheFly"}) {
        Rig rig(vol);
        rig.eep->camera.set(orbitCamera());
        rig.eep->imageSize.set({40, 32});
        rig.rc->shading.set(true);
        rig.rc->gradients.set(g);
        images[g[0] == 'o'] = rig.render(*ctx_);
        EXPECT_EQ(vol->representations().get<gl::GradientTexture>() != nullptr, g[0] == 'p')
            << gen << " " << g;
        const RenderDescription scene = rig.rc->renderDescription();
        const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
        EXPECT_LE(compare(images[g[0] == 'o'], ref).maxAbs, 5.0 / 255.0) << gen << " " << g;
        vol->representations().clear();
      }
      const ImageStats st = compare(images[0], images[1]);
      worst = std::max(worst, st.maxAbs);
      EXPECT_FALSE(st.anyNaN);
      // Half floats hold each difference to 2^-11 of itself.
      EXPECT_LE(st.maxAbs, 0.5 / 255.0) << gen << " " << toString(format);
      // Through the brick pool: its gradient slots hold the dense texture's texels (8 more bytes
      // per slot texel than on the fly), so the image is the dense precomputed one.
      std::size_t poolBytes[2] = {0, 0};
      for (const char* g : {"precomputed", "onTheFly"}) {
        Rig rig(vol);
        rig.eep->camera.set(orbitCamera());
        rig.eep->imageSize.set({40, 32});
        rig.rc->shading.set(true);
        rig.rc->volumeSampling.set("pool");
        rig.rc->poolBrickSize.set(8);
        rig.rc->gradients.set(g);
        const std::size_t before = gl::gpuBytesLive();
        const std::vector<float> pooled = rig.render(*ctx_);
        poolBytes[g[0] == 'o'] = gl::gpuBytesLive() - before;
        EXPECT_EQ(vol->representations().get<gl::GradientTexture>(), nullptr) << gen << " " << g;
        const ImageStats ps = compare(pooled, images[g[0] == 'o']);
        worstPool = std::max(worstPool, ps.maxAbs);
        EXPECT_LE(ps.maxAbs, 0.05 / 255.0) << gen << " " << toString(format) << " pool " << g;
        vol->representations().clear();
      }
      EXPECT_GT(poolBytes[0], poolBytes[1] + 8 * 15 * 19 * 22) << gen << " " << toString(format);
    }
  }
  std::cout << "max |precomputed - on the fly|: " << worst * 255.0
            << " / 255; |pool - dense|: " << worstPool * 255.0 << " / 255\n";
  // NaN voxels keep the on-the-fly gradients (no texture is made).
  auto vol = constantVolume({6, 6, 6}, 0.5f);
  reinterpret_cast<float*>(vol->mutableData())[7] = std::numeric_limits<float>::quiet_NaN();
  vol->computeRanges();
  Rig rig(vol);
  rig.eep->imageSize.set({8, 8});
  rig.rc->shading.set(true);
  for (float v : rig.render(*ctx_)) ASSERT_FALSE(std::isnan(v));
  EXPECT_EQ(vol->representations().get<gl::GradientTexture>(), nullptr);
}

TEST_P(VolumeRaycasterTest, NaNVoxelsNeverMakeNaNPixels) {
  auto vol = constantVolume({6, 6, 6}, 0.5f);
  auto* f = reinterpret_cast<float*>(vol->mutableData());
  for (std::size_t i = 0; i < vol->voxelCount(); i += 3)
    f[i] = std::numeric_limits<float>::quiet_NaN();
  Rig rig(vol);
  rig.eep->camera.set(orbitCamera());
  rig.eep->imageSize.set({16, 16});
  rig.rc->shading.set(true);
  for (float v : rig.render(*ctx_)) ASSERT_FALSE(std::isnan(v));
}

TEST_P(VolumeRaycasterTest, ZeroGradientShadesAsUnlit) {
  auto vol = constantVolume({6, 6, 6}, 0.7f);
  Rig rig(vol);
  rig.eep->camera.set(orbitCamera());
  rig.eep->imageSize.set({16, 16});
  const std::vector<float> unshaded = rig.render(*ctx_);
  rig.rc->shading.set(true);
  const std::vector<float> shaded = rig.render(*ctx_);
  EXPECT_LE(compare(shaded, unshaded).maxAbs, 1e-6);
  EXPECT_FALSE(compare(shaded, unshaded).anyNaN);
}

TEST_P(VolumeRaycasterTest, DegenerateVolumesAndCameraInside) {
  auto one = constantVolume({1, 1, 1}, 1.0f);
  Rig rig(one);
  rig.eep->imageSize.set({8, 8});
  Camera inside;
  inside.lookFrom = {0.1, 0.05, 0.2};  // inside the unit box
  rig.eep->camera.set(inside);
  rig.rc->transferFunction.set(TransferFunction({{0.0, {1, 1, 1, 0.3}}, {1.0, {1, 1, 1, 0.3}}}));
  rig.rc->background.set(glm::dvec4(0.0));
  const auto& px = rig.render(*ctx_);
  for (std::size_t i = 0; i < px.size(); i += 4) {
    ASSERT_FALSE(std::isnan(px[i + 3]));
    EXPECT_GT(px[i + 3], 0.0f);  // every ray starts inside the medium
  }
}

TEST_P(VolumeRaycasterTest, Rgba8OutputIsTheQuantisedFloatImage) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U8, 1);
  Rig rig(vol);
  rig.eep->camera.set(orbitCamera());
  rig.eep->imageSize.set({24, 24});
  const std::vector<float> full = rig.render(*ctx_);
  rig.rc->outputFormat.set("rgba8");
  const std::vector<float> eight = rig.render(*ctx_);
  EXPECT_EQ(rig.keep->image->format(), PixelFormat::RGBA8);
  EXPECT_LE(compare(eight, full).maxAbs, 0.5 / 255.0 + 1e-6);
  for (float v : eight) EXPECT_NEAR(v * 255.0f, std::round(v * 255.0f), 1e-3f);
}

TEST_P(VolumeRaycasterTest, BrickPoolSamplingMatchesDenseSampling) {
  for (const std::string& gen : {std::string("blob"), std::string("strands")}) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 28}, VoxelFormat::U8, 5);
    Rig rig(vol);
    rig.eep->camera.set(orbitCamera());
    rig.eep->imageSize.set({32, 32});
    rig.rc->shading.set(true);
    const std::vector<float> dense = rig.render(*ctx_);
    rig.rc->volumeSampling.set("pool");
    rig.rc->poolBrickSize.set(8);
    const std::vector<float> pooled = rig.render(*ctx_);
    EXPECT_LE(compare(pooled, dense).maxAbs, 1.0 / 255.0) << gen;
    EXPECT_FALSE(compare(pooled, dense).anyNaN);
  }
}

TEST_P(VolumeRaycasterTest, ThePoolRendersVolumesBeyondTheTextureLimit) {
  // 4096 voxels along x: more than llvmpipe's 2048 3D-texture limit.
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {4096, 4, 4}, VoxelFormat::U8, 1);
  Rig rig(vol);
  rig.eep->camera.set(orbitCamera());
  rig.eep->imageSize.set({24, 24});
  EXPECT_THROW(rig.render(*ctx_), Error);  // dense: a clear error
  rig.rc->volumeSampling.set("pool");
  const auto& px = rig.render(*ctx_);
  const RenderDescription scene = rig.rc->renderDescription();
  const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
  const ImageStats st = compare(px, ref);
  EXPECT_FALSE(st.anyNaN);
  EXPECT_LE(st.maxAbs, 2.0 / 255.0);
}

TEST_P(VolumeRaycasterTest, NearestFilteringShowsNoLabelBetweenTwoOthers) {
  // Labels 0 and 2 side by side; the transfer function shows only label 1. Trilinear
  // interpolation passes through 1 at the boundary and shows it; the nearest voxel never does.
  const glm::ivec3 d(8, 8, 8);
  std::vector<std::byte> bytes(static_cast<std::size_t>(d.x) * d.y * d.z);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = i % 8 < 4 ? std::byte{0} : std::byte{2};
  auto vol = std::make_shared<Volume>(d, VoxelFormat::U8, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / 8));
  vol->computeRanges();
  for (const char* sampling : {"dense", "pool"}) {
    Rig rig(vol);
    rig.eep->camera.set(orbitCamera());
    rig.eep->imageSize.set({24, 24});
    rig.rc->transferFunction.set(TransferFunction({{0.0, {1, 0, 0, 0}},
                                                   {0.4, {1, 0, 0, 0}},
                                                   {0.5, {1, 0, 0, 1}},
                                                   {0.6, {1, 0, 0, 0}},
                                                   {1.0, {1, 0, 0, 0}}}));
    rig.rc->volumeSampling.set(sampling);
    auto redOf = [](const std::vector<float>& px) {
      double red = 0.0;
      for (std::size_t i = 0; i < px.size(); i += 4) red += px[i];
      return red;
    };
    EXPECT_GT(redOf(rig.render(*ctx_)), 1.0) << sampling;  // linear: label 1 shows
    rig.rc->volumeFilter.set("nearest");
    EXPECT_EQ(redOf(rig.render(*ctx_)), 0.0) << sampling;  // nearest: nothing between 0 and 2
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(VolumeRaycasterTest);

TEST(VolumeRaycasterBackends, EglAndOSMesaAgreeWithin1Over255) {
  const auto file = sourceDir() / "workspaces" / "default.vfw";
  std::vector<float> images[2];
  int i = 0;
  for (gl::Backend b : {gl::Backend::Egl, gl::Backend::OSMesa}) {
    auto net = loadWorkspace(file);
    applyPropertyAssignment(*net, "eep.imageSize=[160,160]");
    net->remove("export");
    auto& keep = static_cast<KeepImage&>(net->add("keep", std::make_unique<KeepImage>()));
    net->connect("raycaster.image", "keep.image");
    auto ctx = glEvaluationContext(b);
    Evaluator(*net).evaluate(*ctx);
    images[i++] = keep.image->color();
  }
  EXPECT_LE(compare(images[0], images[1]).maxAbs, 1.0 / 255.0);
  // And the default workspace shows something: neither blank nor one flat colour.
  double mean = 0.0, sq = 0.0;
  const std::size_t n = images[0].size() / 4;
  for (std::size_t p = 0; p < n; ++p) {
    const double lum = images[0][p * 4] + images[0][p * 4 + 1] + images[0][p * 4 + 2];
    mean += lum / static_cast<double>(n);
    sq += lum * lum / static_cast<double>(n);
  }
  EXPECT_GT(std::sqrt(sq - mean * mean), 0.1);
}

// Full precision is made two ways (docs/accuracy.md): texture filtering where the driver filters
// 16-bit textures exactly (u8 widened), eight texelFetch elsewhere (GPUs). Forcing the probe's
// answer to "not exact" runs the texelFetch path here: both must give the same image, for every
// voxel format (f32 with NaN voxels too), both filters, dense and pool, shaded and not; and the
// texelFetch path must match the reference on its own.
TEST_P(VolumeRaycasterTest, BothFullPrecisionPathsGiveTheSameImage) {
  std::vector<std::pair<std::string, std::shared_ptr<Volume>>> volumes;
  for (VoxelFormat f : {VoxelFormat::U8, VoxelFormat::I16}) {
    volumes.emplace_back(toString(f),
                         io::generateVolume(io::VolumeGenerator::Noise, {18, 16, 14}, f, 4));
  }
  auto nan = io::generateVolume(io::VolumeGenerator::Blob, {18, 16, 14}, VoxelFormat::F32, 4);
  auto* px = reinterpret_cast<float*>(nan->mutableData());
  for (std::size_t i = 0; i < nan->voxelCount(); i += 7)
    px[i] = std::numeric_limits<float>::quiet_NaN();
  nan->computeRanges();
  volumes.emplace_back("f32 with NaN", nan);
  auto& glctx = ctx_->get<gl::Context>();
  const int probed = gl::filtersExactly(glctx) ? 1 : 0;
  double worst = 0.0, worstRef = 0.0;
  for (const auto& [name, vol] : volumes) {
    for (const char* filter : {"linear", "nearest"}) {
      for (const char* sampling : {"dense", "pool"}) {
        for (bool shading : {false, true}) {
          std::vector<float> images[2];
          for (int manual = 0; manual < 2; ++manual) {
            glctx.exactFilteringProbe = manual ? 0 : probed;
            Rig rig(vol);
            rig.eep->camera.set(orbitCamera());
            rig.eep->imageSize.set({16, 14});
            rig.rc->volumeFilter.set(filter);
            rig.rc->volumeSampling.set(sampling);
            rig.rc->shading.set(shading);
            rig.rc->ertThreshold.set(1.0);
            images[manual] = rig.render(*ctx_);
            if (manual) {
              const auto ref = reference::renderReference(
                  rig.rc->renderDescription(),
                  reference::optionsMatching(rig.rc->renderDescription()));
              worstRef = std::max(worstRef, compare(images[1], ref).maxAbs);
              EXPECT_LE(compare(images[1], ref).maxAbs, 3.0 / 255.0)
                  << name << " " << filter << " " << sampling << (shading ? " shaded" : "");
            }
          }
          const double d = compare(images[0], images[1]).maxAbs;
          worst = std::max(worst, d);
          EXPECT_LE(d, 1e-4) << name << " " << filter << " " << sampling
                             << (shading ? " shaded" : "");
        }
      }
    }
  }
  glctx.exactFilteringProbe = probed;
  std::cout << "probe says " << (probed == 1 ? "exact" : "not exact")
            << "; max |filtered - texelFetch| " << worst * 255.0
            << "/255, texelFetch against the reference " << worstRef * 255.0 << "/255\n";
}

// A driver that ends shader loops early (llvmpipe: 65535 iterations) would cut long rays short
// and render too little light without a word; the ray caster refuses with the largest rate that
// works instead.
TEST_P(VolumeRaycasterTest, RaysLongerThanTheDriversLoopLimitAreAnError) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {64, 64, 64}, VoxelFormat::U8, 1);
  Rig rig(vol);
  rig.eep->imageSize.set({8, 8});
  rig.render(*ctx_);
  const int limit = gl::loopIterationLimit(ctx_->get<gl::Context>());
  if (limit == 0) GTEST_SKIP() << "this driver has no loop limit up to 2^20 iterations";
  EXPECT_GE(limit, 1024);
  // 64 voxels' diagonal at 1000 samples per voxel: 110,851 samples in one loop.
  rig.rc->samplingRate.set(1000.0);
  try {
    rig.render(*ctx_);
    ADD_FAILURE() << "no error for rays beyond the loop limit " << limit;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ends a shader loop after " + std::to_string(limit)),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("samplingRate <="), std::string::npos) << e.what();
  }
}
