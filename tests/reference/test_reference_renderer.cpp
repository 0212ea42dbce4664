// The reference renderer's own accuracy: closed-form cases and self-convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>

#include "processors/processor_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/image_metrics.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::reference;
using voxflow::test::constantVolume;

namespace {
RenderDescription constantScene(std::shared_ptr<Volume> v, double a) {
  RenderDescription d;
  d.volume = std::move(v);
  d.transferFunction = TransferFunction({{0.0, {1, 1, 1, a}}, {1.0, {1, 1, 1, a}}});
  d.background = glm::dvec4(0.0);
  return d;
}
}  // namespace

TEST(ReferenceRenderer, HomogeneousSlabIsOneMinusExpSigmaL) {
  auto vol = constantVolume({8, 8, 8}, 1.0f);
  RenderDescription d = constantScene(vol, 0.2);
  d.camera.projection = Projection::Orthographic;
  d.camera.lookFrom = {0, 0, 3};
  d.camera.orthoHeight = 0.5;
  d.imageSize = {6, 6};
  const double sigma = -std::log(1 - 0.2) / vol->referenceLength();
  const double exact = 1 - std::exp(-sigma * 1.0);
  for (double rate : {4.0, 16.0, 64.0}) {
    ReferenceOptions opt;
    opt.samplingRate = rate;
    const auto px = renderReference(d, opt);
    const double dt = vol->referenceLength() / rate;
    for (std::size_t i = 3; i < px.size(); i += 4) {
      // The quadrature is exact up to one step of dt at the segment's ends.
      EXPECT_NEAR(px[i], exact, sigma * dt * (1 - exact) * 1.01) << "rate " << rate;
    }
  }
}

TEST(ReferenceRenderer, HomogeneousSphereMatchesChordLengths) {
  // A ball of constant medium of radius 0.35: along each ray alpha = 1 - exp(-sigma * chord).
  const int n = 64;
  std::vector<float> f(static_cast<std::size_t>(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const glm::dvec3 p = (glm::dvec3(x, y, z) + 0.5) / double(n) - 0.5;
        // A ramp across the surface, linear in r over +-1 voxel: trilinear interpolation puts
        // the 0.5 level on the sphere itself (up to curvature), unlike a binary voxelisation.
        const double v = 0.5 + (0.35 - glm::length(p)) * n / 2.0;
        f[(static_cast<std::size_t>(z) * n + y) * n + x] =
            static_cast<float>(std::clamp(v, 0.0, 1.0));
      }
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto vol = std::make_shared<Volume>(glm::ivec3(n), VoxelFormat::F32, std::move(bytes));
  vol->setSpacing(glm::dvec3(1.0 / n));
  vol->setValueRange({0.0, 1.0});
  RenderDescription d;
  d.volume = vol;
  // Opaque-ish medium only where the interpolated value exceeds 0.5: the surface sits on the
  // sphere of radius 0.35 within a fraction of a voxel.
  d.transferFunction = TransferFunction({{0.0, {1, 1, 1, 0}},
                                         {0.5, {1, 1, 1, 0}},
                                         {0.5000001, {1, 1, 1, 0.05}},
                                         {1.0, {1, 1, 1, 0.05}}});
  d.background = glm::dvec4(0.0);
  d.camera.projection = Projection::Orthographic;
  d.camera.lookFrom = {0, 0, 3};
  d.camera.orthoHeight = 1.0;
  d.imageSize = {21, 21};
  ReferenceOptions opt;
  opt.samplingRate = 32;
  const auto px = renderReference(d, opt);
  const double sigma = -std::log(1 - 0.05) / vol->referenceLength();
  const double voxel = 1.0 / n;
  for (int y = 0; y < 21; ++y) {
    for (int x = 0; x < 21; ++x) {
      const double wx = ((x + 0.5) / 21 * 2 - 1) * 0.5, wy = ((y + 0.5) / 21 * 2 - 1) * 0.5;
      const double r2 = wx * wx + wy * wy;
      if (r2 > (0.35 - 2 * voxel) * (0.35 - 2 * voxel)) continue;  // skip the rim
      const double chord = 2 * std::sqrt(0.35 * 0.35 - r2);
      const double exact = 1 - std::exp(-sigma * chord);
      // Each end of the chord is found within one step (dt = voxel / 32) plus a little
      // curvature error of the ramp.
      const double tol = sigma * (2 * voxel / 32 + 0.05 * voxel) * (1 - exact);
      EXPECT_NEAR(px[(static_cast<std::size_t>(y) * 21 + x) * 4 + 3], exact, tol) << x << "," << y;
    }
  }
}

TEST(ReferenceRenderer, SelfConvergence) {
  // Halving the step changes the image by less than the stated tolerance, and by less each time.
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {32, 32, 32}, VoxelFormat::U8, 3);
  RenderDescription d;
  d.volume = vol;
  d.transferFunction = TransferFunction({{0.0, {0, 0, 0, 0}},
                                         {0.3, {0.2, 0.4, 1.0, 0.05}},
                                         {0.6, {1.0, 0.5, 0.1, 0.4}},
                                         {1.0, {1, 1, 1, 0.9}}});
  d.camera.lookFrom = {0.9, 0.5, 1.3};
  d.imageSize = {48, 48};
  double previous = 1.0;
  std::vector<double> last;
  for (double rate : {4.0, 8.0, 16.0, 32.0}) {
    ReferenceOptions opt;
    opt.samplingRate = rate;
    auto px = renderReference(d, opt);
    if (!last.empty()) {
      double maxDiff = 0.0;
      for (std::size_t i = 0; i < px.size(); ++i)
        maxDiff = std::max(maxDiff, std::abs(px[i] - last[i]));
      std::cout << "rate " << rate / 2 << " -> " << rate << ": max change " << maxDiff * 255.0
                << " / 255\n";
      EXPECT_LT(maxDiff, previous);
      previous = maxDiff;
    }
    last = std::move(px);
  }
  EXPECT_LT(previous, 1.0 / 255.0);  // 16 -> 32 samples per voxel: below one 8-bit step
}

TEST(ReferenceRenderer, RejectsBadInput) {
  RenderDescription d;
  EXPECT_THROW(renderReference(d, {}), Error);
  d = constantScene(constantVolume({2, 2, 2}, 1.0f), 0.5);
  ReferenceOptions opt;
  opt.samplingRate = 0.0;
  EXPECT_THROW(renderReference(d, opt), Error);
}

TEST(ImageMetrics, KnownDifferences) {
  Image a({4, 2}, PixelFormat::RGBA32F), b({4, 2}, PixelFormat::RGBA32F);
  std::vector<float> pa(32, 0.5f), pb(32, 0.5f);
  pb[0] = 0.5f + 4.0f / 255.0f;  // one channel of one pixel
  a.setColor(pa);
  b.setColor(pb);
  const ImageMetrics m = compareImages(a, b);
  EXPECT_NEAR(m.maxAbs, 4.0 / 255.0, 1e-6);
  EXPECT_NEAR(m.rmse, std::sqrt((4.0 / 255.0) * (4.0 / 255.0) / 32.0), 1e-6);
  EXPECT_EQ(m.failPixels, 1u);
  EXPECT_DOUBLE_EQ(m.failFraction(), 1.0 / 8.0);
  EXPECT_NEAR(m.psnr, 20 * std::log10(1 / m.rmse), 1e-9);
  EXPECT_TRUE(std::isinf(compareImages(a, a).psnr));
  auto diff = amplifiedDifference(a, b, 10.0);
  EXPECT_NEAR(diff->pixel(0, 0).r, 40.0f / 255.0f, 1e-5);
  EXPECT_FLOAT_EQ(diff->pixel(1, 0).r, 0.0f);
  Image c({3, 3}, PixelFormat::RGBA32F);
  EXPECT_THROW(compareImages(a, c), Error);
}
