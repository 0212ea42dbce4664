// Pre-integrated classification (docs/accuracy.md): the table against the transfer function's
// exact integrals and an independent quadrature; the ESS ray casters stay lossless against brute
// force with it; and on narrow transfer functions it converges where point sampling does not.
#include <cmath>
#include <random>

#include "bvh/bvh_raycaster.hpp"
#include "gl/gl_test_util.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/converged_reference.hpp"
#include "voxflow/reference/image_metrics.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

// Three peaks each 1% of the range wide and a spike one LUT texel (1/1023) wide.
TransferFunction narrowPeaks() {
  std::vector<TFPoint> p{{0.0, {0, 0, 0, 0}}};
  const glm::dvec3 colors[3] = {{1, 0.3, 0.2}, {0.2, 1, 0.3}, {0.3, 0.4, 1}};
  const double centres[3] = {0.35, 0.55, 0.75};
  for (int i = 0; i < 3; ++i) {
    p.push_back({centres[i] - 0.005, glm::dvec4(colors[i], 0.0)});
    p.push_back({centres[i], glm::dvec4(colors[i], 0.6)});
    p.push_back({centres[i] + 0.005, glm::dvec4(colors[i], 0.0)});
  }
  const double spike = 0.9;
  p.push_back({spike - 0.5 / 1023, {1, 1, 1, 0}});
  p.push_back({spike, {1, 1, 1, 0.8}});
  p.push_back({spike + 0.5 / 1023, {1, 1, 1, 0}});
  p.push_back({1.0, {0, 0, 0, 0}});
  return TransferFunction(p);
}

// Independent: composite Simpson on the transfer function evaluated pointwise.
TransferFunction::Segment simpson(const TransferFunction& tf, double a, double b, int n) {
  double depth = 0.0;
  glm::dvec3 colorDepth(0.0);
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    const glm::dvec4 c = tf.evaluate(a + (b - a) * i / n);
    const double tau = -std::log1p(-std::min(c.a, 1.0 - 1e-15));
    depth += w * tau;
    colorDepth += w * tau * glm::dvec3(c);
  }
  TransferFunction::Segment s;
  s.depth = depth / (3.0 * n);
  s.color = depth > 0 ? colorDepth / depth : glm::dvec3(0.0);
  return s;
}

}  // namespace

TEST(PreIntegration, SegmentIntegralsEqualAnIndependentQuadrature) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 20; ++t) {
    std::vector<TFPoint> pts;
    for (int i = 0; i < 6; ++i) {
      pts.push_back({u(rng), {u(rng), u(rng), u(rng), 0.95 * u(rng)}});
    }
    const TransferFunction tf(pts);
    for (int k = 0; k < 20; ++k) {
      const double a = 1.2 * u(rng) - 0.1, b = 1.2 * u(rng) - 0.1;
      const auto exact = tf.integrateSegment(a, b);
      const auto numeric = simpson(tf, std::min(a, b), std::max(a, b), 20000);
      EXPECT_NEAR(exact.depth, numeric.depth, 1e-5 * (1.0 + numeric.depth)) << a << " " << b;
      if (numeric.depth > 1e-3) {
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(exact.color[c], numeric.color[c], 1e-4);
      }
      // Symmetric, and a point is the point classification.
      EXPECT_DOUBLE_EQ(tf.integrateSegment(b, a).depth, exact.depth);
    }
    const glm::dvec4 c = tf.evaluate(0.4);
    EXPECT_NEAR(tf.integrateSegment(0.4, 0.4).depth, -std::log1p(-c.a), 1e-12);
  }
}

TEST(PreIntegration, OpaqueIntervalsAreOpaqueAndPointsOfAlphaOneAreIntegrable) {
  const TransferFunction tf(
      {{0.0, {1, 0, 0, 0}}, {0.5, {1, 0, 0, 1}}, {0.6, {0, 1, 0, 1}}, {0.7, {0, 1, 0, 0}}});
  const auto opaque = tf.integrateSegment(0.4, 0.65);
  EXPECT_EQ(opaque.depth, TransferFunction::kOpaqueDepth);
  EXPECT_NEAR(opaque.color.r, 0.5, 1e-9);  // the mean colour over [0.5, 0.6]
  // A ramp reaching alpha 1 at one value only: -ln(1 - a) is log-singular there, its integral
  // finite: over [0, 0.5] with a = 2v, the mean of -ln(1 - 2v) is 1.
  const auto ramp = tf.integrateSegment(0.0, 0.5);
  EXPECT_NEAR(ramp.depth, 1.0, 1e-9);
}

// The prefix integrals the GL casters difference: at the table's values, a difference of two
// entries is the segment's exact integral (depth and colour), an opaque interval shows in the
// opaque part, and a TF without one has an empty opaque part.
TEST(PreIntegration, PrefixIntegralsDifferenceToTheSegmentIntegrals) {
  const TransferFunction tf = narrowPeaks();
  const int n = 1024;
  const auto prefix = tf.prefixIntegrals(n);
  ASSERT_EQ(prefix.size(), static_cast<std::size_t>(2 * n));
  EXPECT_FALSE(tf.hasOpaqueInterval());
  for (int i = 0; i < n; i += 37) {
    for (int k = i + 1; k < n; k += 53) {
      const double lo = i / double(n - 1), hi = k / double(n - 1);
      const auto s = tf.integrateSegment(lo, hi);
      const glm::dvec4 d =
          prefix[static_cast<std::size_t>(2 * k)] - prefix[static_cast<std::size_t>(2 * i)];
      EXPECT_NEAR(d.w / (hi - lo), s.depth, 1e-9 * (1.0 + s.depth)) << i << " " << k;
      if (s.depth > 1e-6) {
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(d[c] / d.w, s.color[c], 1e-9);
      }
      EXPECT_EQ(prefix[static_cast<std::size_t>(2 * k + 1)].w, 0.0);
    }
  }
  const TransferFunction opaque(
      {{0.0, {1, 0, 0, 0}}, {0.5, {1, 0, 0, 1}}, {0.6, {0, 1, 0, 1}}, {0.7, {0, 1, 0, 0}}});
  EXPECT_TRUE(opaque.hasOpaqueInterval());
  const auto p = opaque.prefixIntegrals(11);
  EXPECT_NEAR(p[2 * 10 + 1].w, 0.1, 1e-12);                    // the opaque length [0.5, 0.6]
  EXPECT_NEAR(p[2 * 10 + 1].x / p[2 * 10 + 1].w, 0.5, 1e-12);  // its mean red
}

namespace {
template <class Caster>
void expectLosslessPreIntegrated(EvaluationContext& ctx) {
  double worst = 0.0;
  for (const char* gen : {"strands", "blob"}) {
    auto vol =
        io::generateVolume(io::volumeGeneratorFromString(gen), {40, 36, 30}, VoxelFormat::U8, 5);
    CasterAgainstBruteForce<Caster> rig(vol);
    rig.brute->transferFunction.set(narrowPeaks());
    rig.brute->classification.set("preintegrated");
    rig.brute->ertThreshold.set(1.0);
    for (int brick : {4, 8}) {
      for (const char* sampling : {"dense", "pool"}) {
        for (bool shading : {false, true}) {
          // (rate, refinement): refined stretches follow the field into neighbouring cells,
          // which the ESS casters must have resident and must not skip.
          for (auto [rate, refinement] : {std::pair{1.0, 1}, {2.5, 1}, {1.0, 12}}) {
            rig.ess->brickSize.set(brick);
            rig.brute->volumeSampling.set(sampling);
            rig.brute->shading.set(shading);
            rig.brute->samplingRate.set(rate);
            rig.brute->refinement.set(refinement);
            const double d = rig.render(ctx);
            worst = std::max(worst, d);
            EXPECT_LE(d, 1.0 / 255.0)
                << gen << " bricks " << brick << " " << sampling << (shading ? " shaded" : "")
                << " rate " << rate << " refinement " << refinement;
          }
        }
      }
    }
  }
  std::cout << "max |ESS - brute force|, pre-integrated: " << worst * 255.0 << "/255\n";
}
}  // namespace

class PreIntegratedCasters : public BackendTest {};

TEST_P(PreIntegratedCasters, OctreeSkipsOnlyWhatBruteForceLeavesTransparent) {
  expectLosslessPreIntegrated<OctreeRaycaster>(*ctx_);
}
TEST_P(PreIntegratedCasters, BvhSkipsOnlyWhatBruteForceLeavesTransparent) {
  expectLosslessPreIntegrated<BvhRaycaster>(*ctx_);
}
TEST_P(PreIntegratedCasters, LightFieldBricksSkipOnlyWhatBruteForceLeavesTransparent) {
  expectLosslessPreIntegrated<BrickLightFieldRaycaster>(*ctx_);
}

TEST_P(PreIntegratedCasters, NarrowPeaksConvergeWherePointSamplingDoesNot) {
  auto& ctx = ctx_;
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {40, 40, 40}, VoxelFormat::U8, 1);
  CasterAgainstBruteForce<OctreeRaycaster> rig(vol);
  rig.brute->transferFunction.set(narrowPeaks());
  rig.brute->ertThreshold.set(1.0);
  rig.eep->imageSize.set({40, 40});
  rig.render(*ctx);
  reference::ConvergenceOptions co;
  co.startRate = 16;
  co.maxRate = 128;
  const auto ref = reference::renderConvergedReference(rig.brute->renderDescription(), co);
  EXPECT_TRUE(ref.converged) << ref.errorEstimate * 255.0 << "/255 at rate " << ref.rate;
  auto errorAt = [&](const char* classification, double rate) {
    rig.brute->classification.set(classification);
    rig.brute->samplingRate.set(rate);
    rig.render(*ctx);
    return reference::compareImages(*rig.bruteImage->image, *ref.image);
  };
  std::vector<reference::ImageMetrics> pre, point;
  for (double rate : {1.0, 4.0, 16.0}) {
    pre.push_back(errorAt("preintegrated", rate));
    point.push_back(errorAt("pointwise", rate));
    std::cout << "rate " << rate << ": pre-integrated max " << pre.back().maxAbs * 255.0
              << "/255 mean " << pre.back().meanAbs * 255.0 << "/255; pointwise max "
              << point.back().maxAbs * 255.0 << "/255 mean " << point.back().meanAbs * 255.0
              << "/255\n";
    EXPECT_LT(pre.back().meanAbs, 0.5 * point.back().meanAbs) << rate;
  }
  // Second order: two halvings of the step cut the pre-integrated error by well over 4x (point
  // sampling, first order on these peaks, by about 4x at best).
  EXPECT_GT(pre[1].meanAbs / pre[2].meanAbs, 6.0);
  EXPECT_LE(pre[2].maxAbs, 3.0 / 255.0);
}

// Refined (adaptive refinement: stretches follow the trilinear field), pre-integration at one
// sample per voxel resolves what point sampling and plain pre-integration need many samples for:
// within 1/255 of the converged reference, where plain pre-integration is tens of /255 off at
// rate 1. And the GL casters' refinement integrates what the reference's
// does at the same rate and tolerance (its own implementation, in double, with exact integrals).
TEST_P(PreIntegratedCasters, RefinedStretchesConvergeAtOneSamplePerVoxel) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {40, 40, 40}, VoxelFormat::U8, 1);
  CasterAgainstBruteForce<OctreeRaycaster> rig(vol);
  rig.brute->transferFunction.set(narrowPeaks());
  rig.brute->ertThreshold.set(1.0);
  rig.brute->classification.set("preintegrated");
  rig.brute->transferFunctionResolution.set(2048);
  rig.eep->imageSize.set({40, 40});
  rig.render(*ctx_);
  reference::ConvergenceOptions co;
  co.startRate = 4;
  co.maxRate = 64;
  const auto ref = reference::renderConvergedReference(rig.brute->renderDescription(), co);
  EXPECT_TRUE(ref.converged) << ref.errorEstimate * 255.0 << "/255 at rate " << ref.rate;
  EXPECT_LE(ref.rate, 16.0) << "the refined reference should converge at a moderate rate";
  auto errorAt = [&](int refinement, const char* sampling) {
    rig.brute->refinement.set(refinement);
    rig.brute->volumeSampling.set(sampling);
    rig.brute->samplingRate.set(1.0);
    rig.render(*ctx_);
    return reference::compareImages(*rig.bruteImage->image, *ref.image);
  };
  const auto plain = errorAt(1, "dense");
  for (const char* sampling : {"dense", "pool"}) {
    const auto refined = errorAt(12, sampling);
    std::cout << sampling << ", rate 1: refined max " << refined.maxAbs * 255.0 << "/255 mean "
              << refined.meanAbs * 255.0 << "/255; plain max " << plain.maxAbs * 255.0
              << "/255 mean " << plain.meanAbs * 255.0 << "/255\n";
    EXPECT_LE(refined.maxAbs, 1.0 / 255.0) << sampling;
    EXPECT_LE(refined.meanAbs, 0.05 / 255.0) << sampling;
    EXPECT_GT(plain.maxAbs, 10.0 * refined.maxAbs);
  }
  // Against the reference refined the same way at the same rate: what is left is float rounding
  // and tau taken constant over each of the 65536 prefix entries.
  rig.brute->volumeSampling.set("dense");
  for (int refinement : {3, 12}) {
    rig.brute->refinement.set(refinement);
    rig.render(*ctx_);
    const RenderDescription d = rig.brute->renderDescription();
    ASSERT_EQ(d.refinement.maxChords, refinement);
    const auto same = reference::compareImages(
        *rig.bruteImage->image, *reference::renderReferenceImage(d, reference::optionsMatching(d)));
    std::cout << "refinement " << refinement
              << " against the reference refined alike: " << same.summary() << "\n";
    EXPECT_LE(same.maxAbs, 0.1 / 255.0) << refinement;
    EXPECT_LE(same.meanAbs, 0.01 / 255.0) << refinement;
  }
}

// Refinement that cannot apply is an error, found by validate too, not a silent no-op.
TEST(PreIntegration, RefinementThatCannotApplyIsAnError) {
  VolumeRaycaster caster;
  caster.setIdentifier("raycaster");
  caster.refinement.set(12);
  EXPECT_THROW(caster.checkStatically(), Error);  // pointwise
  caster.classification.set("preintegrated");
  EXPECT_NO_THROW(caster.checkStatically());
  caster.refinement.set(4);
  try {
    caster.checkStatically();
    ADD_FAILURE() << "refinement 4 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().property, "refinement");
    EXPECT_NE(std::string(e.what()).find("multiple of 3"), std::string::npos) << e.what();
  }
  caster.refinement.set(6);
  caster.volumeFilter.set("nearest");
  EXPECT_THROW(caster.checkStatically(), Error);
  caster.volumeFilter.set("linear");
  caster.volumePrecision.set("hardware");
  EXPECT_THROW(caster.checkStatically(), Error);
}

// Values beyond the value range (here: a range narrower than the data) take the transfer
// function's end classification for the part of each segment that lies there, as the reference
// integrates it.
TEST_P(PreIntegratedCasters, SegmentsReachingBeyondTheValueRangeMatchTheReference) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {32, 32, 32}, VoxelFormat::F32, 2);
  vol->setValueRange({0.2, 0.6});
  CasterAgainstBruteForce<OctreeRaycaster> rig(vol);
  rig.brute->transferFunction.set(TransferFunction(
      {{0.0, {0.2, 0.4, 1, 0}}, {0.5, {1, 0.5, 0.2, 0.3}}, {1.0, {1, 1, 0.8, 0.6}}}));
  rig.brute->classification.set("preintegrated");
  rig.brute->ertThreshold.set(1.0);
  rig.brute->samplingRate.set(3.0);
  rig.render(*ctx_);
  const RenderDescription d = rig.brute->renderDescription();
  const auto ref = reference::renderReferenceImage(d, reference::optionsMatching(d));
  const auto m = reference::compareImages(*rig.bruteImage->image, *ref);
  std::cout << "beyond the value range, pre-integrated GL against the reference at its rate: "
            << m.summary() << "\n";
  EXPECT_LE(m.maxAbs, 3.0 / 255.0);
  EXPECT_LE(m.meanAbs, 0.3 / 255.0);
  // The volume shows, beyond the range's top too (values above 0.6 classify as the TF's end).
  const auto& px = rig.bruteImage->image->color();
  int bright = 0;
  for (std::size_t i = 0; i < px.size(); i += 4) bright += px[i] > 0.3f;
  EXPECT_GT(bright, 100);
}

// Pre-integrated, the GL casters integrate what the reference integrates at the same rate: the
// whole [entry, exit] of each ray, partial first and last stretches included, and flat
// stretches (front == back, e.g. values clamped at the range's ends) with their full colour. A
// noise volume, whose border is visible and reaches the range's ends, then matches the reference
// to float precision, for every caster (each must take the end stretches exactly once).
TEST_P(PreIntegratedCasters, TheRaysEndsAreIntegratedAsTheReferenceDoes) {
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {28, 24, 20}, VoxelFormat::U8, 3);
  const TransferFunction tf(
      {{0.0, {0.2, 0.4, 1, 0.02}}, {0.6, {1, 0.5, 0.2, 0.1}}, {1.0, {1, 1, 0.8, 0.3}}});
  auto check = [&](auto& rig, const char* name) {
    rig.brute->transferFunction.set(tf);
    rig.brute->classification.set("preintegrated");
    rig.brute->ertThreshold.set(1.0);
    for (double rate : {0.7, 2.0}) {
      rig.brute->samplingRate.set(rate);
      rig.render(*ctx_);
      const RenderDescription d = rig.brute->renderDescription();
      const auto ref = reference::renderReferenceImage(d, reference::optionsMatching(d));
      const double brute = reference::compareImages(*rig.bruteImage->image, *ref).maxAbs;
      const double caster = reference::compareImages(*rig.casterImage->image, *ref).maxAbs;
      std::cout << name << " rate " << rate << ": brute force " << brute * 255.0 << "/255, caster "
                << caster * 255.0 << "/255 from the reference at its rate\n";
      EXPECT_LE(brute, 0.5 / 255.0) << rate;
      EXPECT_LE(caster, 0.5 / 255.0) << name << " " << rate;
    }
  };
  CasterAgainstBruteForce<OctreeRaycaster> octree(vol);
  check(octree, "octree");
  CasterAgainstBruteForce<BvhRaycaster> bvh(vol);
  check(bvh, "bvh");
  CasterAgainstBruteForce<BrickLightFieldRaycaster> lfdvr(vol);
  check(lfdvr, "lfdvr");
}

VOXFLOW_INSTANTIATE_BACKENDS(PreIntegratedCasters);
