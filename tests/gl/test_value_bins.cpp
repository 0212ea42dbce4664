// The per-sample value-bin test of the point-classified ray casters (VALUE_BINS,
// glsl/lib/transfer_function.glsl): a sample whose bin the transfer function leaves transparent
// skips the LUT fetch, so no value that the LUT lookup makes visible may ever fall in such a bin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gl/gl_test_util.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

// The LUT as RaycasterBase uploads it: 1D, RGBA32F, linear filtering.
std::vector<glm::vec2> probe(const TransferFunction& tf, int lutSize,
                             const std::vector<float>& values) {
  gl::ShaderCache cache;
  auto program = cache.compute("tests/value_bins_probe.comp");
  const auto lut = tf.opticalDepthLut(lutSize);
  gl::Texture tex(GL_TEXTURE_1D, GL_RGBA32F, glm::ivec3(lutSize, 1, 1), GL_LINEAR);
  tex.upload(GL_RGBA, GL_FLOAT, lut.data());
  tex.bind(gl::binding::TEX_TRANSFER_FUNCTION);
  const std::uint64_t bins = ess::contributesMask(tf, 64, lutSize)[0];
  glProgramUniform2ui(program->id(), program->location("contributingBins"),
                      static_cast<GLuint>(bins & 0xffffffffu), static_cast<GLuint>(bins >> 32));
  program->set("transferFunctionSize", lutSize);
  program->set("count", static_cast<int>(values.size()));
  gl::Buffer in(values.size() * sizeof(float), values.data());
  gl::Buffer out(values.size() * sizeof(glm::vec2));
  in.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_POSITIONS);
  out.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_VALUES);
  program->dispatchCovering({static_cast<int>(values.size()), 1, 1}, {64, 1, 1});
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<glm::vec2> r(values.size());
  out.download(0, r.size() * sizeof(glm::vec2), r.data());
  return r;
}

// Values across and beyond [0, 1], densest at the bins' edges and the LUT's texel centres.
std::vector<float> probeValues(int lutSize) {
  std::vector<float> v;
  for (int i = -200; i <= 64 * 64 + 200; ++i) v.push_back(static_cast<float>(i) / (64.0f * 64.0f));
  for (int b = 0; b <= 64; ++b) {
    const float edge = static_cast<float>(b) / 64.0f;
    for (float f = edge, k = 0; k < 4; ++k) {
      v.push_back(f);
      f = std::nextafter(f, -1.0f);
    }
    for (float f = edge, k = 0; k < 4; ++k) {
      v.push_back(f);
      f = std::nextafter(f, 2.0f);
    }
  }
  for (int i = 0; i < lutSize; ++i) {
    const float c = static_cast<float>(i) / static_cast<float>(std::max(lutSize - 1, 1));
    v.push_back(c);
    v.push_back(std::nextafter(c, -1.0f));
    v.push_back(std::nextafter(c, 2.0f));
  }
  return v;
}

}  // namespace

class ValueBinsTest : public BothBackends {};

TEST_P(ValueBinsTest, NoVisibleValueFallsInASkippedBin) {
  auto ctx = gl::Context::create(GetParam());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0, skipped = 0;
  for (int lutSize : {2, 7, 64, 256, 1024, 4096}) {
    const auto values = probeValues(lutSize);
    for (int trial = 0; trial < 12; ++trial) {
      // One or two narrow windows, some centred exactly on a bin edge, some at the range's ends.
      std::vector<TFPoint> points{{0.0, {1, 1, 1, 0}}};
      const int windows = 1 + trial % 2;
      std::vector<double> centres;
      for (int w = 0; w < windows; ++w) {
        double c = unit(rng);
        if (trial % 3 == 0) c = std::round(c * 64.0) / 64.0;
        if (trial == 4) c = 0.0;
        if (trial == 7) c = 1.0;
        centres.push_back(c);
      }
      std::sort(centres.begin(), centres.end());
      const double half = 0.3 / 1024.0 + unit(rng) / 256.0;
      double last = 0.0;
      for (double c : centres) {
        const double lo = std::max(c - half, last + 1e-6), hi = std::min(c + half, 1.0);
        if (!(lo < hi)) continue;
        points.push_back({lo, {1, 0.5, 0.2, 0}});
        points.push_back({0.5 * (lo + hi), {1, 0.5, 0.2, 0.7}});
        points.push_back({hi, {1, 0.5, 0.2, 0}});
        last = hi;
      }
      if (last < 1.0) points.push_back({1.0, {1, 1, 1, 0}});
      const TransferFunction tf(points);
      const auto r = probe(tf, lutSize, values);
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (r[i].x > 0.0f) {
          ASSERT_EQ(r[i].y, 1.0f) << "value " << values[i] << " is visible (opacity " << r[i].x
                                  << ") but its bin is skipped; LUT " << lutSize << ", trial "
                                  << trial;
        }
        ++checked;
        if (r[i].y == 0.0f) ++skipped;
      }
    }
  }
  // The test means something only if bins are skipped.
  EXPECT_GT(skipped, checked / 4);
}

VOXFLOW_INSTANTIATE_BACKENDS(ValueBinsTest);
