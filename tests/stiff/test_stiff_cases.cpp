// The stiff and extreme case suite (ctest label `stiff`): every ray caster in kRayCasters is run
// through every case and compared with the reference renderer at the ray caster's own sampling
// rate and early-termination threshold, so what remains is precision and robustness. Each case
// asserts no NaN or Inf pixel and states its own error bound. Later ray casters join by adding
// one line to kRayCasters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>

#include "bvh/bvh_raycaster.hpp"
#include "ess/ess_info_generator.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/image_metrics.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

// Cases are designated initialisers that leave defaulted members out on purpose; GCC 12 warns
// about that even though every member has a default.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace {

// ---- the ray casters under test -------------------------------------------------------------

struct RayCasterEntry {
  const char* name;
  std::function<std::unique_ptr<Processor>()> make;
  bool needsBrickInfo = false;     // fed by an ESSInfoGenerator with bricks of 4 (many levels)
  const char* sampling = nullptr;  // forces volumeSampling; else the case's own
  const char* classification = "pointwise";
  int refinement = 1;  // > 1: pre-integrated stretches follow the trilinear field
  // Early termination, the same for the caster and its brute-force comparison. The light-field
  // caster's is its default, 1: it terminates per sub-buffer only, so with 0.99 its image may
  // hold up to 1 - 0.99 more light than brute force's (tested on its own:
  // BrickLightFieldRaycasterTest.EarlyTerminationAddsAtMostWhatTheThresholdLeaves).
  double ertThreshold = 0.99;
};
const std::vector<RayCasterEntry> kRayCasters = {
    {"VolumeRaycaster", [] { return std::make_unique<VolumeRaycaster>(); }},
    {"OctreeRaycaster", [] { return std::make_unique<OctreeRaycaster>(); }, true},
    {"OctreeRaycasterPool", [] { return std::make_unique<OctreeRaycaster>(); }, true, "pool"},
    {"BrickLightFieldRaycaster", [] { return std::make_unique<BrickLightFieldRaycaster>(); }, true,
     nullptr, "pointwise", 1, 1.0},
    {"BvhRaycaster", [] { return std::make_unique<BvhRaycaster>(); }, true, "pool"},
    // Pre-integrated classification through the same cases (the reference pre-integrates too).
    {"VolumeRaycasterPreIntegrated", [] { return std::make_unique<VolumeRaycaster>(); }, false,
     nullptr, "preintegrated"},
    {"OctreeRaycasterPreIntegrated", [] { return std::make_unique<OctreeRaycaster>(); }, true,
     nullptr, "preintegrated"},
    {"BrickLightFieldRaycasterPreIntegrated",
     [] { return std::make_unique<BrickLightFieldRaycaster>(); }, true, nullptr, "preintegrated", 1,
     1.0},
    // Refined pre-integration (the reference refines alike).
    {"VolumeRaycasterRefined", [] { return std::make_unique<VolumeRaycaster>(); }, false, nullptr,
     "preintegrated", 12},
    {"OctreeRaycasterRefined", [] { return std::make_unique<OctreeRaycaster>(); }, true, nullptr,
     "preintegrated", 12},
};

// ---- cases ----------------------------------------------------------------------------------

std::shared_ptr<Volume> floatVolume(glm::ivec3 dims, const std::function<float(int, int, int)>& f) {
  std::vector<float> v(static_cast<std::size_t>(dims.x) * dims.y * dims.z);
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x)
        v[(static_cast<std::size_t>(z) * dims.y + y) * dims.x + x] = f(x, y, z);
  std::vector<std::byte> bytes(v.size() * 4);
  std::memcpy(bytes.data(), v.data(), bytes.size());
  auto vol = std::make_shared<Volume>(dims, VoxelFormat::F32, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / std::max({dims.x, dims.y, dims.z})));
  vol->computeRanges();
  return vol;
}

std::shared_ptr<Volume> generated(io::VolumeGenerator g, glm::ivec3 d,
                                  VoxelFormat f = VoxelFormat::U8) {
  return io::generateVolume(g, d, f, 1);
}

TransferFunction ramp(double alpha) {
  return TransferFunction({{0.0, {0.1, 0.2, 0.9, 0.0}},
                           {0.4, {0.2, 0.6, 1.0, 0.0}},
                           {0.6, {1.0, 0.6, 0.2, alpha}},
                           {1.0, {1.0, 1.0, 0.8, alpha}}});
}

Camera lookingFrom(glm::dvec3 eye, double fov = 38.0) {
  Camera c;
  c.lookFrom = eye;
  c.fovY = fov;
  return c;
}

Camera orthographicAlongZ(double height) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.lookFrom = {0, 0, 3};
  c.orthoHeight = height;
  return c;
}

struct StiffCase {
  std::string name;
  std::function<std::shared_ptr<Volume>()> volume;
  TransferFunction tf = ramp(0.5);
  Camera camera = lookingFrom({0.9, 0.6, 1.4});
  glm::ivec2 size{24, 24};
  double samplingRate = 2.0;
  bool shading = false;
  // Error bound against the reference at the same sampling rate: at most `failFraction` of the
  // pixels may differ by more than 2/255, and none by more than `maxAbs`.
  double maxAbs = 2.0 / 255.0;
  double failFraction = 0.0;
  std::string note;                      // why the bound is what it is
  std::string volumeSampling = "dense";  // "pool": through the brick pool
};

std::vector<StiffCase> stiffCases() {
  using G = io::VolumeGenerator;
  std::vector<StiffCase> c;
  auto add = [&](StiffCase s) { c.push_back(std::move(s)); };
  // Stiff media.
  add({.name = "opaque_thin_shell",
       .volume =
           [] {
             return generated(G::SphereShell, {32, 32, 32});
           },
       .tf = ramp(1.0),
       .maxAbs = 0.1,
       .failFraction = 0.04,
       .note = "alpha 1: a silhouette pixel flips wholly when GPU filtering rounds across the "
               "opaque threshold"});
  add({.name = "alpha_per_step_over_0999",
       .volume =
           [] {
             return generated(G::Blob, {24, 24, 24});
           },
       .tf = TransferFunction(
           {{0.0, {1, 1, 1, 0}}, {0.3, {1, 0.5, 0.2, 0.9999999}}, {1.0, {0.2, 0.5, 1, 0.9999999}}}),
       .samplingRate = 1.0,
       .maxAbs = 0.05,
       .failFraction = 0.06,
       .note = "each step is opaque: silhouette pixels flip wholly"});
  add({.name = "thin_column_alpha_1e4_rate_100",
       // 512 voxels of alpha 1e-4 at 100 samples per voxel: per-sample opacity ~1e-6, where
       // 1 - exp(-x) in float is off by up to 6% and a float sum drops the increments' low bits.
       // (Not 1000 per voxel: llvmpipe ends a loop after 65535 iterations, docs/accuracy.md.)
       .volume =
           [] {
             return floatVolume({4, 4, 512}, [](int, int, int) { return 0.5f; });
           },
       .tf = TransferFunction({{0.0, {1, 0.8, 0.6, 1e-4}}, {1.0, {1, 0.8, 0.6, 1e-4}}}),
       .camera = orthographicAlongZ(0.006),
       .size = {6, 6},
       .samplingRate = 100.0,
       .maxAbs = 0.5 / 255.0,
       .note = "expm1-accurate sample opacity and Kahan-compensated compositing"});
  add({.name = "f32_value_range_below_1e38",
       // A value range narrower than float's smallest normal: scaled by its inverse in float,
       // every sample would be infinite (a solid box).
       .volume =
           [] {
             return floatVolume({16, 16, 16}, [](int x, int y, int z) {
               return 1e-39f * static_cast<float>((x + 2 * y + 3 * z) % 11) / 10.0f;
             });
           },
       .note = "normalised in double before upload"});
  add({.name = "f32_values_1e6_to_1e6_plus_1",
       // Subtracting 1e6 from 1e6 + f in float leaves f to 1/16: the values are normalised in
       // double before upload instead.
       .volume =
           [] {
             return floatVolume({16, 16, 16}, [](int x, int y, int z) {
               return 1.0e6f + static_cast<float>((3 * x + 5 * y + 7 * z) % 17) / 16.0f;
             });
           },
       .note = "normalised in double before upload"});
  add({.name = "tf_spike_one_lut_texel",
       // f32: llvmpipe filters 8-bit textures to 8-bit results, which never land in the spike.
       .volume =
           [] {
             return generated(G::Noise, {24, 24, 24}, VoxelFormat::F32);
           },
       .tf = TransferFunction({{0.0, {0, 0, 0, 0}},
                               {0.5 - 1.0 / 1023, {1, 1, 1, 0}},
                               {0.5, {1, 0.3, 0.1, 0.9}},
                               {0.5 + 1.0 / 1023, {1, 1, 1, 0}},
                               {1.0, {0, 0, 0, 0}}}),
       .samplingRate = 4.0,
       .maxAbs = 0.7,
       .failFraction = 0.35,
       .note = "the 1024-entry LUT cannot hold a spike one texel wide (it blurs it over two "
               "entries); the reference evaluates it exactly"});
  // Step sizes.
  add({.name = "step_1_1000_voxel",
       .volume =
           [] {
             return generated(G::Blob, {8, 8, 8});
           },
       .size = {8, 8},
       .samplingRate = 1000.0,
       .maxAbs = 3.0 / 255.0,
       .failFraction = 0.05,
       .note = "thousands of float steps per ray accumulate rounding"});
  add({.name = "step_larger_than_volume",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .samplingRate = 0.035,
       .maxAbs = 0.25,
       .failFraction = 0.1,
       .note = "at most one sample per ray: whether a ray gets it depends on rounding at the box"});
  // Rays along faces, edges, diagonals and through corners.
  add({.name = "rays_along_edges_and_faces",
       .volume =
           [] {
             return generated(G::Noise, {8, 8, 8});
           },
       .camera = orthographicAlongZ(2.0),
       .size = {2, 2},
       .note = "every ray lies exactly on two faces of the box: both renderers count the "
               "boundary as inside"});
  add({.name = "rays_parallel_to_faces",
       .volume =
           [] {
             return generated(G::Noise, {12, 12, 12});
           },
       .camera = orthographicAlongZ(1.5),
       .size = {17, 17}});
  add({.name = "ray_through_corners",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .camera = lookingFrom({2, 2, 2}, 30.0),
       .size = {9, 9}});
  // Cameras.
  add({.name = "camera_inside",
       .volume =
           [] {
             return generated(G::Noise, {16, 16, 16});
           },
       .camera = lookingFrom({0.1, 0.05, 0.2}, 60.0)});
  add({.name = "camera_on_boundary",
       .volume =
           [] {
             return generated(G::Noise, {16, 16, 16});
           },
       .camera = lookingFrom({0.0, 0.0, 0.5}, 60.0)});
  add({.name = "camera_1e6_diagonals_away",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .camera =
           [] {
             Camera cam = lookingFrom({0.0, 0.2, 1.7320508e6}, 4.0e-5);
             cam.nearPlane = 1.0;
             cam.farPlane = 1.0e7;
             return cam;
           }(),
       .maxAbs = 0.06,
       .failFraction = 0.25,
       .note = "float entry distances (1.7e6) shift the sample phase; the error is quadrature "
               "error of a random phase, not a wrong image"});
  add({.name = "orthographic",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .camera =
           [] {
             Camera cam = lookingFrom({0.9, 0.6, 1.4});
             cam.projection = Projection::Orthographic;
             return cam;
           }()});
  add({.name = "fov_1_degree",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .camera = lookingFrom({0, 0.3, 60}, 1.0),
       .maxAbs = 4.0 / 255.0,
       .failFraction = 0.02,
       .note = "entry distances of 60 in float: the sample phase rounds to 1e-5 of dt"});
  add({.name = "fov_170_degrees",
       .volume =
           [] {
             return generated(G::Noise, {16, 16, 16});
           },
       .camera = lookingFrom({0.05, 0.03, 0.52}, 170.0),
       .size = {48, 48},
       .maxAbs = 4.0 / 255.0,
       .failFraction = 0.01,
       .note = "rays up to 85 degrees off axis; 8-bit filtering of the u8 volume on llvmpipe"});
  // Volumes.
  add({.name = "volume_1x1x1",
       .volume =
           [] {
             return floatVolume({1, 1, 1}, [](int, int, int) { return 1.0f; });
           },
       .tf = TransferFunction({{0.0, {1, 0.5, 0.2, 0.3}}, {1.0, {1, 0.5, 0.2, 0.3}}})});
  add({.name = "volume_1xNxN",
       .volume =
           [] {
             return generated(G::Noise, {1, 16, 16});
           },
       .maxAbs = 3.0 / 255.0,
       .failFraction = 0.005,
       .note = "a slab one voxel thick: every sample sits on the clamped border"});
  add({.name = "volume_4096x4x4",
       .volume =
           [] {
             return generated(G::Noise, {4096, 4, 4});
           },
       .camera =
           [] {
             // The box is a needle 1 x 1/1024 x 1/1024: look at it from close by.
             Camera cam = lookingFrom({0.1, 0.0015, 0.003}, 40.0);
             cam.lookTo = {0.1, 0.0, 0.0};
             cam.nearPlane = 1e-5;
             return cam;
           }(),
       .maxAbs = 3.0 / 255.0,
       .failFraction = 0.005,
       .note = "beyond llvmpipe's 2048 3D-texture limit: rendered through the brick pool; rays "
               "graze a needle four voxels thick",
       .volumeSampling = "pool"});
  add({.name = "spacing_1_1_20",
       .volume =
           [] {
             auto v = generated(G::Blob, {16, 16, 4});
             v->setSpacing({1.0 / 16, 1.0 / 16, 20.0 / 16});
             return v;
           },
       .camera = lookingFrom({6, 4, 9})});
  add({.name = "mirrored_model_matrix",
       .volume =
           [] {
             auto v = generated(G::Blob, {16, 12, 8});
             glm::dmat4 m = v->modelMatrix();
             m = glm::scale(glm::dmat4(1.0), glm::dvec3(-1, 1, 1)) * m;
             v->setModelMatrix(m);
             return v;
           },
       .shading = true,
       .maxAbs = 5.0 / 255.0,
       .failFraction = 0.005,
       .note = "shaded: gradients of 8-bit-weighted GPU filtering"});
  // Data.
  add({.name = "nan_and_inf_voxels",
       .volume =
           [] {
             return floatVolume({12, 12, 12}, [](int x, int y, int z) {
               const int k = (x * 7 + y * 13 + z * 3) % 11;
               if (k == 0) return std::numeric_limits<float>::quiet_NaN();
               if (k == 1) return std::numeric_limits<float>::infinity();
               if (k == 2) return -std::numeric_limits<float>::infinity();
               return static_cast<float>(x + y + z) / 33.0f;
             });
           },
       .note = "non-finite voxels are transparent in both renderers (validity channel on the "
               "GPU)"});
  add({.name = "constant_volume_shaded",
       .volume =
           [] {
             return floatVolume({10, 10, 10}, [](int, int, int) { return 0.7f; });
           },
       .tf = TransferFunction({{0.0, {1, 0.5, 0.2, 0.2}}, {1.0, {1, 0.5, 0.2, 0.2}}}),
       .shading = true});
  add({.name = "u16_full_range", .volume = [] {
         auto v = generated(G::Noise, {16, 16, 16}, VoxelFormat::U16);
         v->setValueRange({0.0, 65535.0});
         return v;
       }});
  add({.name = "f32_pm_1e30", .volume = [] {
         return floatVolume({12, 12, 12}, [](int x, int y, int z) {
           return static_cast<float>(((x + y + z) % 5 - 2) * 0.5e30);
         });
       }});
  // Images.
  add({.name = "image_1x1",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .size = {1, 1}});
  add({.name = "image_4097x3",
       .volume =
           [] {
             return generated(G::Blob, {16, 16, 16});
           },
       .camera = lookingFrom({0.2, 0.1, 1.0}, 10.0),
       .size = {4097, 3}});
  return c;
}

// source -> entry/exit points -> ray caster -> sink, with the camera linked, set up for `c`.
struct Rig {
  Network net;
  Processor* caster = nullptr;
  KeepImage* keep = nullptr;
  Rig(const StiffCase& c, const RayCasterEntry& rc) {
    net.add("source", std::make_unique<FixedVolume>(c.volume()));
    auto& eep = static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
    caster = &net.add("raycaster", rc.make());
    keep = static_cast<KeepImage*>(&net.add("keep", std::make_unique<KeepImage>()));
    connectRayCastingChain(net);
    if (rc.needsBrickInfo) {
      addEssInfoFor(net, "raycaster", 4);
    }
    eep.camera.set(c.camera);
    eep.imageSize.set(c.size);
    static_cast<TransferFunctionProperty&>(net.property("raycaster.transferFunction")).set(c.tf);
    static_cast<FloatProperty&>(net.property("raycaster.samplingRate")).set(c.samplingRate);
    static_cast<BoolProperty&>(net.property("raycaster.shading")).set(c.shading);
    // The entry's early termination (their defaults differ: the light-field caster's is
    // lossless), so an ESS caster is compared with brute force at the same settings.
    static_cast<FloatProperty&>(net.property("raycaster.ertThreshold")).set(rc.ertThreshold);
    static_cast<OptionProperty&>(net.property("raycaster.classification")).set(rc.classification);
    static_cast<IntProperty&>(net.property("raycaster.refinement")).set(rc.refinement);
    if (Property* p = caster->property("volumeSampling")) {
      static_cast<OptionProperty&>(*p).set(rc.sampling ? rc.sampling : c.volumeSampling.c_str());
    }
    // The ESS casters' traversal through every case, never the occupancy-driven march.
    if (Property* p = caster->property("marchAboveOccupancy")) {
      static_cast<FloatProperty&>(*p).set(1.0);
    }
  }
  RenderDescription scene() const {
    return dynamic_cast<ReferenceComparable&>(*caster).renderDescription();
  }
};

struct Outcome {
  bool rendered = false;
  std::string error;
  reference::ImageMetrics metrics;
  bool nonFinite = false;
  double coverage = 0.0;  // fraction of pixels the volume changed from the background
  std::shared_ptr<const Image> image;
};

Outcome runCase(const StiffCase& c, const RayCasterEntry& rc, EvaluationContext& ctx,
                bool againstReference = true) {
  Rig rig(c, rc);
  Outcome o;
  try {
    Evaluator(rig.net).evaluate(ctx);
  } catch (const Error& e) {
    o.error = e.what();
    return o;
  }
  o.rendered = true;
  o.image = rig.keep->image;
  if (!againstReference) return o;
  const auto& px = rig.keep->image->color();
  for (float v : px) o.nonFinite = o.nonFinite || !std::isfinite(v);
  std::size_t covered = 0;
  for (std::size_t i = 0; i < px.size(); i += 4) covered += px[i] + px[i + 1] + px[i + 2] > 1e-4f;
  o.coverage = static_cast<double>(covered) / static_cast<double>(px.size() / 4);
  const RenderDescription scene = rig.scene();
  const auto ref = reference::renderReferenceImage(scene, reference::optionsMatching(scene));
  o.metrics = reference::compareImages(*rig.keep->image, *ref, 2.0 / 255.0);
  return o;
}

}  // namespace

class StiffSuite : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(StiffSuite, NoNonFinitePixelsAndBoundedError) {
  const StiffCase c = stiffCases()[static_cast<std::size_t>(std::get<0>(GetParam()))];
  const RayCasterEntry& rc = kRayCasters[static_cast<std::size_t>(std::get<1>(GetParam()))];
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  const Outcome o = runCase(c, rc, *ctx);
  if (!o.rendered && rc.refinement > 1 && o.error.find("ends a shader loop") != std::string::npos) {
    // Refined steps run inner loops; a driver whose loop limit they would pass must refuse
    // (as it does here, llvmpipe) rather than cut rays short.
    std::cout << "[stiff] " << rc.name << " " << c.name << ": refused: " << o.error << "\n";
    return;
  }
  ASSERT_TRUE(o.rendered) << o.error;
  EXPECT_FALSE(o.nonFinite) << c.name;
  std::cout << "[stiff] " << rc.name << " " << c.name << ": " << o.metrics.summary()
            << "  volume covers " << std::fixed << std::setprecision(1) << o.coverage * 100.0
            << "% of the image | bound: max " << std::setprecision(2) << c.maxAbs * 255.0
            << "/255, " << std::setprecision(1) << c.failFraction * 100.0 << "% | " << c.note
            << "\n";
  EXPECT_LE(o.metrics.maxAbs, c.maxAbs) << c.name << ": " << c.note;
  EXPECT_LE(o.metrics.failFraction(), c.failFraction) << c.name << ": " << c.note;
  if (rc.needsBrickInfo) {
    // Empty-space skipping must not change the image: the brute-force ray caster on the same
    // volume storage (dense texture, or a pool of the same bricks), within 1/255.
    RayCasterEntry brute = kRayCasters.front();
    brute.sampling = rc.sampling;
    brute.classification = rc.classification;
    brute.refinement = rc.refinement;
    brute.ertThreshold = rc.ertThreshold;
    brute.needsBrickInfo = true;  // through the pool: the same bricks in the same slots
    const Outcome b = runCase(c, brute, *ctx, false);
    ASSERT_TRUE(b.rendered) << b.error;
    const double d = compare(o.image->color(), b.image->color()).maxAbs;
    std::cout << "[stiff] " << rc.name << " " << c.name << ": max |" << rc.name
              << " - VolumeRaycaster| " << d * 255.0 << "/255\n";
    EXPECT_LE(d, 1.0 / 255.0) << c.name;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, StiffSuite,
    ::testing::Combine(::testing::Range(0, static_cast<int>(stiffCases().size())),
                       ::testing::Range(0, static_cast<int>(kRayCasters.size()))),
    [](const ::testing::TestParamInfo<std::tuple<int, int>>& p) {
      return stiffCases()[static_cast<std::size_t>(std::get<0>(p.param))].name + "_" +
             kRayCasters[static_cast<std::size_t>(std::get<1>(p.param))].name;
    });

// Error against the fine reference (16 samples per voxel, no early termination) falls as the
// step shrinks, allowing the wiggle sharp TF features give: each halving may not raise the
// error by more than 10%, and the finest step must beat the coarsest by 4x.
TEST(StiffStepSweep, ErrorFallsAsTheStepShrinks) {
  for (const RayCasterEntry& rc : kRayCasters) {
    auto ctx = glEvaluationContext(gl::Backend::Auto);
    StiffCase c;
    c.volume = [] { return generated(io::VolumeGenerator::Blob, {24, 24, 24}); };
    c.size = {32, 32};
    std::vector<double> errors;
    for (double rate : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0}) {
      c.samplingRate = rate;
      Rig rig(c, rc);
      static_cast<FloatProperty&>(rig.net.property("raycaster.ertThreshold")).set(1.0);
      Evaluator(rig.net).evaluate(*ctx);
      const auto ref = reference::renderReferenceImage(rig.scene(), {});
      errors.push_back(reference::compareImages(*rig.keep->image, *ref).rmse);
      std::cout << "[stiff] " << rc.name << " rate " << rate << ": RMSE " << errors.back() << "\n";
    }
    if (rc.refinement > 1) {
      // Refined stretches follow the field: on this smooth, unshaded blob the quadrature error
      // is gone at every rate, and what is left is the reference's own (rate 16, unrefined).
      for (double e : errors) EXPECT_LT(e, 1.0e-4) << rc.name;
      continue;
    }
    for (std::size_t i = 1; i < errors.size(); ++i) EXPECT_LE(errors[i], errors[i - 1] * 1.1);
    EXPECT_LT(errors.back() * 4.0, errors.front());
  }
}

TEST(StiffStepSweep, LongRaysKeepTheirCompensatedSum) {
  // A ray that may take more than 2048 samples composites with a Kahan carry (COMPENSATED,
  // RaycasterBase): pre-integrated, 1000 samples per voxel through the blob, its float image is
  // within 4e-7 of the reference (1.3e-7 measured), where a plain sum of its ~10,000 stretches
  // was off by 8e-7. The bound on short rays, 2n 2^-24, is what every other case checks.
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  StiffCase c;
  c.volume = [] { return generated(io::VolumeGenerator::Blob, {8, 8, 8}); };
  c.size = {8, 8};
  c.samplingRate = 1000.0;
  const RayCasterEntry& rc = kRayCasters[5];
  ASSERT_STREQ(rc.name, "VolumeRaycasterPreIntegrated");
  Rig rig(c, rc);
  Evaluator(rig.net).evaluate(*ctx);
  const RenderDescription scene = rig.scene();
  const auto ref = reference::renderReferenceImage(scene, reference::optionsMatching(scene));
  EXPECT_LT(reference::compareImages(*rig.keep->image, *ref).maxAbs, 4.0e-7);
}
