// The brick pool returns what the dense texture returns, for resident bricks; NaN otherwise.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "gl/gl_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/brick_pool.hpp"
#include "voxflow/gl/volume_texture.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
struct Probe {
  std::vector<float> dense, pool;
};

Probe probe(const Volume& vol, const gl::BrickPool& pool, const std::vector<glm::vec4>& positions,
            gl::Context& ctx) {
  gl::ShaderCache cache;
  auto program = cache.compute("tests/brick_pool_probe.comp");
  auto dense = gl::volumeTexture(vol, ctx, gl::filtersExactly(ctx));
  gl::Buffer in(positions.size() * sizeof(glm::vec4), positions.data());
  gl::Buffer out(positions.size() * 2 * sizeof(float));
  in.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_POSITIONS);
  out.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_VALUES);
  dense->texture->bind(gl::binding::TEX_VOLUME);
  pool.bind(*program, 3, 4, 5);
  program->set("denseVolume", 2);
  program->set("denseValueMap", dense->valueMap);
  program->set("count", static_cast<int>(positions.size()));
  program->dispatchCovering({static_cast<int>(positions.size()), 1, 1}, {64, 1, 1});
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<float> v(positions.size() * 2);
  out.download(0, v.size() * sizeof(float), v.data());
  Probe p;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    p.dense.push_back(v[2 * i]);
    p.pool.push_back(v[2 * i + 1]);
  }
  return p;
}

// Per position, the dense gradient texture's gradient and the pool's gradient slots'.
struct GradientProbe {
  std::vector<glm::vec3> dense, pool;
};

GradientProbe probeGradients(const Volume& vol, const gl::BrickPool& pool,
                             const std::vector<glm::vec4>& positions, gl::Context& ctx) {
  gl::ShaderCache cache;
  auto program = cache.compute("tests/brick_pool_gradient_probe.comp");
  auto dense = gl::gradientTexture(vol, ctx);
  gl::Buffer in(positions.size() * sizeof(glm::vec4), positions.data());
  gl::Buffer out(positions.size() * 2 * sizeof(glm::vec4));
  in.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_POSITIONS);
  out.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_VALUES);
  dense->texture->bind(2);
  pool.bind(*program, 3, 4, gl::binding::TEX_GRADIENT);
  program->set("denseGradient", 2);
  program->set("count", static_cast<int>(positions.size()));
  program->dispatchCovering({static_cast<int>(positions.size()), 1, 1}, {64, 1, 1});
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<glm::vec4> v(positions.size() * 2);
  out.download(0, v.size() * sizeof(glm::vec4), v.data());
  GradientProbe p;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    p.dense.emplace_back(v[2 * i]);
    p.pool.emplace_back(v[2 * i + 1]);
  }
  return p;
}

std::vector<glm::vec4> positionsFor(glm::ivec3 dims, int brick) {
  std::vector<glm::vec4> p;
  std::uint32_t s = 99;
  auto next = [&] {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return (s >> 8) / 16777216.0f;
  };
  for (int i = 0; i < 4000; ++i) p.emplace_back(next(), next(), next(), 0.0f);
  // Positions right at brick boundaries and the volume's faces, where the apron matters.
  for (int k = 0; k <= dims.x; k += brick) {
    for (float off : {-0.51f, -0.5f, -0.25f, 0.0f, 0.25f, 0.5f, 0.51f}) {
      const float x = (static_cast<float>(k) + off) / static_cast<float>(dims.x);
      p.emplace_back(x, next(), next(), 0.0f);
      p.emplace_back(next(), (static_cast<float>(k) + off) / static_cast<float>(dims.y), next(),
                     0.0f);
    }
  }
  p.emplace_back(0.0f, 0.0f, 0.0f, 0.0f);
  p.emplace_back(1.0f, 1.0f, 1.0f, 0.0f);
  return p;
}
}  // namespace

class BrickPoolTest : public BothBackends {};

TEST_P(BrickPoolTest, SamplesMatchTheDenseTexture) {
  auto ctx = gl::Context::create(GetParam());
  for (VoxelFormat f : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::F32}) {
    // Partial far bricks on every axis.
    auto vol = io::generateVolume(io::VolumeGenerator::Noise, {37, 29, 21}, f, 4);
    auto stats = ess::computeBrickStatistics(*vol, 8);
    std::vector<std::uint8_t> all(stats->brickCount(), 1);
    gl::BrickPool pool(*vol, *stats, all, *ctx);
    EXPECT_EQ(pool.residentBricks(), stats->brickCount());
    const auto positions = positionsFor(vol->dimensions(), 8);
    const Probe p = probe(*vol, pool, positions, *ctx);
    double worst = 0.0;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      ASSERT_FALSE(std::isnan(p.pool[i])) << i;
      worst = std::max(worst, static_cast<double>(std::abs(p.pool[i] - p.dense[i])));
    }
    // Both filter the same texels with the same weights: equal up to float rounding of the
    // coordinate transform (weights have 8 fractional bits on llvmpipe).
    EXPECT_LE(worst, 1.0 / 255.0 * 0.02 + 1e-5) << toString(f);
    // The gradient slots hold the dense gradient texture's texels, aprons and the volume's
    // faces included: the same gradients, up to the same rounding.
    gl::BrickPool withGradients(*vol, *stats, all, *ctx, 0, true);
    ASSERT_TRUE(withGradients.hasGradients());
    const GradientProbe g = probeGradients(*vol, withGradients, positions, *ctx);
    double worstGradient = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      worstGradient =
          std::max(worstGradient, static_cast<double>(glm::length(g.pool[i] - g.dense[i])));
      largest = std::max(largest, static_cast<double>(glm::length(g.dense[i])));
    }
    EXPECT_GT(largest, 0.1) << toString(f);
    EXPECT_LE(worstGradient, 0.01 * largest) << toString(f);
    std::cout << toString(f) << ": largest |pool - dense| value " << worst << ", gradient "
              << worstGradient << " (largest gradient " << largest << ")\n";
  }
}

TEST_P(BrickPoolTest, OnlyActiveBricksAreResident) {
  auto ctx = gl::Context::create(GetParam());
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {48, 48, 48}, VoxelFormat::U8, 2);
  auto stats = ess::computeBrickStatistics(*vol, 8);
  const TransferFunction tf({{0.0, {1, 1, 1, 0}}, {0.3, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0.5}}});
  const auto active = ess::activeBricks(*stats, ess::contributesMask(tf, 64));
  gl::BrickPool pool(*vol, *stats, active, *ctx);
  std::size_t count = 0;
  for (auto a : active) count += a;
  ASSERT_GT(count, 0u);
  ASSERT_LT(count, stats->brickCount());
  EXPECT_EQ(pool.residentBricks(), count);
  // Pool bytes: the resident slots (bricks with aprons) plus the page table (8 bytes a brick);
  // u8 texels are 16-bit where the driver filters those exactly (gl::filtersExactly).
  const std::size_t texel = gl::texelLayout(*vol, gl::filtersExactly(*ctx)).texelBytes;
  EXPECT_EQ(pool.poolBytes(), count * 10 * 10 * 10 * texel + stats->brickCount() * 8);
  std::cout << count << " of " << stats->brickCount() << " bricks resident: pool "
            << pool.poolBytes() << " bytes, dense " << vol->byteSize() << " bytes\n";
  const auto positions = positionsFor(vol->dimensions(), 8);
  const Probe p = probe(*vol, pool, positions, *ctx);
  // With gradients: 8 more bytes per slot texel; zero (unlit) where not resident.
  gl::BrickPool withGradients(*vol, *stats, active, *ctx, 0, true);
  EXPECT_EQ(withGradients.poolBytes(), pool.poolBytes() + count * 10 * 10 * 10 * 8);
  const GradientProbe g = probeGradients(*vol, withGradients, positions, *ctx);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const glm::ivec3 lower =
        glm::min(glm::ivec3(glm::floor(glm::clamp(glm::vec3(positions[i]) * 48.0f - 0.5f,
                                                  glm::vec3(0.0f), glm::vec3(47.0f)))),
                 glm::ivec3(47));
    const bool resident = active[stats->index(lower / 8)] != 0;
    if (resident) {
      EXPECT_NEAR(p.pool[i], p.dense[i], 1e-4) << i;
      EXPECT_NEAR(glm::length(g.pool[i] - g.dense[i]), 0.0, 1e-2) << i;
    } else {
      EXPECT_TRUE(std::isnan(p.pool[i])) << i;  // not resident: transparent
      EXPECT_EQ(g.pool[i], glm::vec3(0.0f)) << i;
    }
  }
}

// Streaming: a pool moved through frames and resident sets by update() samples exactly like a
// pool built fresh for each state, while uploading only changed and newly resident bricks.
TEST_P(BrickPoolTest, StreamedUpdatesEqualFreshPools) {
  auto ctx = gl::Context::create(GetParam());
  const glm::ivec3 dims(40, 33, 26);
  auto prev = io::generateVolume(io::VolumeGenerator::Noise, dims, VoxelFormat::U16, 7);
  auto stats = ess::computeBrickStatistics(*prev, 8);
  std::uint32_t s = 12345;
  auto next = [&] {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  };
  auto randomResident = [&](unsigned percent) {
    std::vector<std::uint8_t> r(stats->brickCount());
    for (auto& x : r) x = next() % 100 < percent;
    return r;
  };
  const auto first = prev;
  const auto firstStats = stats;
  for (bool gradients : {false, true}) {
    SCOPED_TRACE(gradients ? "with gradients" : "values only");
    prev = first;
    stats = firstStats;
    auto resident = randomResident(50);
    gl::BrickPool pool(*prev, *stats, resident, *ctx, stats->brickCount(), gradients);
    const auto positions = positionsFor(dims, 8);
    for (int step = 0; step < 6; ++step) {
      // A new frame: a few random voxels change (and so the bricks whose footprint holds them).
      auto vol = std::make_shared<Volume>(*prev);
      auto* voxels = reinterpret_cast<std::uint16_t*>(vol->mutableData());
      for (int k = 0; k < 30; ++k)
        voxels[next() % vol->voxelCount()] = static_cast<std::uint16_t>(next());
      vol->setValueRange(prev->valueRange());
      std::vector<std::uint32_t> changed;
      auto newStats = ess::updateBrickStatistics(*prev, *stats, *vol, changed);
      const auto newResident = randomResident(step % 2 ? 30u : 70u);
      std::size_t expected = 0;
      std::vector<std::uint8_t> isChanged(stats->brickCount(), 0);
      for (auto b : changed) isChanged[b] = 1;
      // Gradient slots read a voxel beyond the apron: the neighbours of changed bricks go too.
      if (gradients) isChanged = ess::dilateBricks(stats->gridDims, isChanged);
      for (std::size_t i = 0; i < newResident.size(); ++i)
        expected += newResident[i] && (isChanged[i] || !resident[i]);
      ASSERT_TRUE(pool.update(*vol, *newStats, newResident, changed));
      EXPECT_EQ(pool.uploadedBricks(), expected) << step;
      gl::BrickPool fresh(*vol, *newStats, newResident, *ctx, 0, gradients);
      const Probe a = probe(*vol, pool, positions, *ctx);
      const Probe b = probe(*vol, fresh, positions, *ctx);
      for (std::size_t i = 0; i < positions.size(); ++i) {
        ASSERT_EQ(std::isnan(a.pool[i]), std::isnan(b.pool[i])) << step << " " << i;
        // The same texels; the slots differ, so the filter weights may round differently.
        if (!std::isnan(a.pool[i])) {
          ASSERT_NEAR(a.pool[i], b.pool[i], 1.0 / 255.0 * 0.02 + 1e-5) << step << " " << i;
        }
      }
      if (gradients) {
        const GradientProbe ga = probeGradients(*vol, pool, positions, *ctx);
        const GradientProbe gb = probeGradients(*vol, fresh, positions, *ctx);
        for (std::size_t i = 0; i < positions.size(); ++i) {
          ASSERT_LE(glm::length(ga.pool[i] - gb.pool[i]), 1e-2f * (1.0f + glm::length(gb.pool[i])))
              << step << " " << i;
        }
      }
      prev = vol;
      stats = newStats;
      resident = newResident;
    }
    // More resident bricks than slots, or another value map: the pool says it cannot stream.
    gl::BrickPool tight(*prev, *stats, randomResident(20), *ctx, 0, gradients);
    EXPECT_FALSE(
        tight.update(*prev, *stats, std::vector<std::uint8_t>(stats->brickCount(), 1), {}));
    auto rescaled = std::make_shared<Volume>(*prev);
    rescaled->setValueRange({0.0, 1000.0});
    EXPECT_FALSE(pool.update(*rescaled, *stats, resident, {}));
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(BrickPoolTest);
