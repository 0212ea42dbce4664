// BrickStatistics, contributes masks and active flags (modules/ess).
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "voxflow/core/error.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::ess;

namespace {
struct Rng {
  std::uint32_t s;
  std::uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
  double uniform() { return (next() >> 8) / 16777216.0; }
  int range(int lo, int hi) {
    return lo + static_cast<int>(next() % static_cast<std::uint32_t>(hi - lo + 1));
  }
};

std::shared_ptr<Volume> randomVolume(Rng& rng, bool f32) {
  const glm::ivec3 d(rng.range(5, 36), rng.range(5, 36), rng.range(5, 36));
  const std::size_t n = static_cast<std::size_t>(d.x) * d.y * d.z;
  std::vector<std::byte> bytes(n * (f32 ? 4 : 1));
  // Mostly empty with a few smooth blobs, so bricks differ.
  const glm::dvec3 c(rng.uniform(), rng.uniform(), rng.uniform());
  const double radius = 0.15 + 0.3 * rng.uniform();
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const glm::dvec3 p = (glm::dvec3(x, y, z) + 0.5) / glm::dvec3(d);
        double v = std::max(0.0, 1.0 - glm::length(p - c) / radius);
        if (rng.uniform() < 0.02) v = rng.uniform();  // speckle
        const std::size_t i = (static_cast<std::size_t>(z) * d.y + y) * d.x + x;
        if (f32) {
          const float f = static_cast<float>(v);
          std::memcpy(bytes.data() + 4 * i, &f, 4);
        } else {
          bytes[i] = std::byte{static_cast<std::uint8_t>(std::lround(v * 255))};
        }
      }
  auto vol =
      std::make_shared<Volume>(d, f32 ? VoxelFormat::F32 : VoxelFormat::U8, std::move(bytes));
  vol->computeRanges();
  vol->setValueRange({0.0, f32 ? 1.0 : 255.0});
  return vol;
}

TransferFunction randomTf(Rng& rng) {
  // Zero alpha except on one or two random windows.
  std::vector<TFPoint> pts{{0.0, {0, 0, 0, 0}}, {1.0, {0, 0, 0, 0}}};
  for (int w = 0; w < rng.range(1, 2); ++w) {
    const double a = rng.uniform() * 0.9, width = 0.01 + 0.1 * rng.uniform();
    pts.push_back({a, {1, 1, 1, 0}});
    pts.push_back({std::min(1.0, a + width / 2), {1, 1, 1, 0.2 + 0.8 * rng.uniform()}});
    pts.push_back({std::min(1.0, a + width), {1, 1, 1, 0}});
  }
  return TransferFunction(pts);
}
}  // namespace

TEST(BrickInfo, GridCoversAnySizeWithPartialFarBricks) {
  auto v = io::generateVolume(io::VolumeGenerator::Noise, {70, 33, 9}, VoxelFormat::U8, 1);
  auto s = computeBrickStatistics(*v, 16);
  EXPECT_EQ(s->gridDims, glm::ivec3(5, 3, 1));
  EXPECT_EQ(s->brickCount(), 15u);
  EXPECT_EQ(s->lastVoxel({4, 2, 0}), glm::ivec3(69, 32, 8));
  EXPECT_EQ(s->coord(s->index({3, 1, 0})), glm::ivec3(3, 1, 0));
  EXPECT_THROW(computeBrickStatistics(*v, 3), Error);
  EXPECT_THROW(computeBrickStatistics(*v, 16, 100), Error);
  auto wide = computeBrickStatistics(*v, 8, 256);
  EXPECT_EQ(wide->wordsPerBrick, 4);
}

TEST(BrickInfo, ContributesMaskFollowsTheTransferFunctionAndItsLut) {
  const TransferFunction tf({{0.0, {1, 1, 1, 0}},
                             {0.5, {1, 1, 1, 0}},
                             {0.55, {1, 1, 1, 0.7}},
                             {0.6, {1, 1, 1, 0}},
                             {1.0, {1, 1, 1, 0}}});
  const auto m = contributesMask(tf, 64);
  for (int b = 0; b < 64; ++b) {
    const bool set = (m[0] >> b) & 1;
    // Alpha > 0 on (0.5, 0.6): bins 32..38 ([0.5, 0.515625) is bin 32, 0.6 is in bin 38), and
    // bin 31 too, whose upper end widened by one LUT texel (1/1023) reaches past 0.5.
    EXPECT_EQ(set, b >= 31 && b <= 38) << "bin " << b;
  }
  EXPECT_EQ(contributesMask(TransferFunction(), 128), std::vector<std::uint64_t>(2, 0));
}

TEST(BrickInfo, ActiveTestIsConservative) {
  // Property test: random volumes and transfer functions; no sample inside an inactive brick
  // may see a contributing value.
  Rng rng{12345};
  int inactiveBricks = 0, activeBricksSeen = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const bool f32 = trial % 2 == 1;
    auto vol = randomVolume(rng, f32);
    const TransferFunction tf = randomTf(rng);
    const int brick = rng.range(4, 12);
    auto s = computeBrickStatistics(*vol, brick);
    const auto active = activeBricks(*s, contributesMask(tf, 64));
    const glm::dvec3 dims(vol->dimensions());
    for (std::size_t i = 0; i < s->brickCount(); ++i) {
      if (active[i]) {
        ++activeBricksSeen;
        continue;
      }
      ++inactiveBricks;
      const glm::ivec3 b = s->coord(i);
      const glm::dvec3 first(s->firstVoxel(b)), last(s->lastVoxel(b));
      for (int k = 0; k < 60; ++k) {
        // A sample anywhere in the brick's extent (voxel coordinates [first, last + 1)).
        const glm::dvec3 u =
            first + glm::dvec3(rng.uniform(), rng.uniform(), rng.uniform()) * (last + 1.0 - first);
        const double raw = reference::sampleTrilinear(*vol, u / dims);
        const ValueRange vr = vol->valueRange();
        const double v = (raw - vr.min) / (vr.max - vr.min);
        ASSERT_EQ(tf.evaluate(v).a, 0.0) << "trial " << trial << " brick " << i << " value " << v;
      }
    }
  }
  // The test means something only if both kinds occurred.
  EXPECT_GT(inactiveBricks, 100);
  EXPECT_GT(activeBricksSeen, 20);
}

TEST(BrickInfo, CellsSetEveryBinBetweenTheirExtremes) {
  // Two voxels 0 and 1 side by side: interpolation passes through every value in between.
  std::vector<float> f(8 * 4 * 4, 0.0f);
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y) f[(z * 4 + y) * 8 + 4] = 1.0f;  // a wall at x = 4
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  Volume v({8, 4, 4}, VoxelFormat::F32, std::move(bytes));
  v.computeRanges();
  auto s = computeBrickStatistics(v, 4);
  // Brick 0 (voxels 0..3) reads voxel 4 through the cell (3, 4): all bins possible.
  EXPECT_EQ(s->mask(0)[0], ~std::uint64_t{0});
  EXPECT_FLOAT_EQ(s->maxValue[0], 1.0f);
  EXPECT_EQ(s->mask(1)[0], ~std::uint64_t{0});
}

TEST(BrickInfo, NonFiniteVoxelsAreSkipped) {
  std::vector<float> f(8 * 8 * 8, 0.0f);
  f[0] = std::numeric_limits<float>::quiet_NaN();
  f[1] = std::numeric_limits<float>::infinity();
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  Volume v({8, 8, 8}, VoxelFormat::F32, std::move(bytes));
  v.computeRanges();
  v.setValueRange({0.0, 1.0});
  auto s = computeBrickStatistics(v, 4);
  EXPECT_EQ(s->mask(0)[0], 1u);  // only bin 0 (value 0)
  EXPECT_FLOAT_EQ(s->maxValue[0], 0.0f);
}

TEST(BrickInfo, SeparablePassMatchesThePerCellPass) {
  // A volume without non-finite voxels takes the separable pass; the same volume with one NaN
  // voxel in its last brick takes the per-cell pass. Bricks away from the NaN must agree.
  Rng rng{777};
  for (int trial = 0; trial < 6; ++trial) {
    auto clean = randomVolume(rng, true);
    std::vector<std::byte> bytes(clean->data(), clean->data() + clean->byteSize());
    const glm::ivec3 d = clean->dimensions();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(bytes.data() + (clean->voxelCount() - 1) * 4, &nan, 4);
    Volume dirty(d, VoxelFormat::F32, std::move(bytes));
    dirty.computeRanges();
    dirty.setValueRange(clean->valueRange());
    const int brick = rng.range(4, 9);
    auto a = computeBrickStatistics(*clean, brick);
    auto b = computeBrickStatistics(dirty, brick);
    const glm::ivec3 nanBrick = (d - 1) / brick;
    for (std::size_t i = 0; i < a->brickCount(); ++i) {
      const glm::ivec3 c = a->coord(i);
      // The NaN voxel is read by its own brick and by neighbours whose apron reaches it.
      if (glm::all(glm::greaterThanEqual(c, nanBrick - 1))) continue;
      EXPECT_EQ(a->mask(i)[0], b->mask(i)[0]) << "trial " << trial << " brick " << i;
      EXPECT_FLOAT_EQ(a->minValue[i], b->minValue[i]);
      EXPECT_FLOAT_EQ(a->maxValue[i], b->maxValue[i]);
    }
  }
}

TEST(BrickInfo, CoarseSummaryGivesTheSameActiveFlags) {
  Rng rng{4242};
  for (int trial = 0; trial < 20; ++trial) {
    auto vol = randomVolume(rng, trial % 2 == 0);
    const int bins = trial % 3 == 0 ? 128 : 64;
    auto stats = computeBrickStatistics(*vol, rng.range(4, 8), bins);
    ASSERT_EQ(stats->coarse.size(), stats->brickCount());
    BrickStatistics fineOnly = *stats;
    fineOnly.coarse.clear();
    const auto mask = contributesMask(randomTf(rng), bins);
    EXPECT_EQ(activeBricks(*stats, mask), activeBricks(fineOnly, mask)) << "trial " << trial;
  }
  // A transfer function covering everything makes every non-empty brick active via the groups.
  auto vol = randomVolume(rng, false);
  auto stats = computeBrickStatistics(*vol, 4);
  const auto all = activeBricks(*stats, std::vector<std::uint64_t>{~std::uint64_t{0}});
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i], stats->mask(i)[0] != 0);
}

namespace {
// A copy of `v` with `count` random voxels set to random values.
std::shared_ptr<Volume> perturbed(const Volume& v, Rng& rng, int count,
                                  std::vector<glm::ivec3>& where) {
  auto out = std::make_shared<Volume>(v.dimensions(), v.format(),
                                      std::vector<std::byte>(v.data(), v.data() + v.byteSize()));
  const glm::ivec3 d = v.dimensions();
  const std::size_t bytes = bytesPerVoxel(v.format());
  for (int k = 0; k < count; ++k) {
    const glm::ivec3 p(rng.range(0, d.x - 1), rng.range(0, d.y - 1), rng.range(0, d.z - 1));
    const std::size_t i = (static_cast<std::size_t>(p.z) * d.y + p.y) * d.x + p.x;
    std::byte* dst = out->mutableData() + i * bytes;
    if (v.format() == VoxelFormat::F32) {
      const float f =
          k % 7 == 3 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(rng.uniform());
      std::memcpy(dst, &f, 4);
    } else {
      // Always a different value, so the voxel really changes.
      dst[0] = std::byte{static_cast<std::uint8_t>(static_cast<int>(dst[0]) + 1 + k % 200)};
    }
    where.push_back(p);
  }
  out->setSpacing(v.spacing());
  out->computeRanges();
  out->setValueRange(v.valueRange());
  return out;
}
}  // namespace

TEST(BrickInfo, ChangedBricksAreThoseWhoseFootprintChanged) {
  Rng rng{99};
  for (int trial = 0; trial < 12; ++trial) {
    auto a = randomVolume(rng, trial % 2 == 1);
    const int brick = 4 + 4 * (trial % 3);
    auto grid = computeBrickStatistics(*a, brick);
    std::vector<glm::ivec3> where;
    auto b = perturbed(*a, rng, trial % 4 == 0 ? 0 : rng.range(1, 6), where);
    const auto changed = changedBricks(*a, *b, *grid);
    // Expected: every brick whose footprint (the brick and its one-voxel apron) holds a change.
    std::vector<std::uint32_t> expected;
    for (std::size_t bi = 0; bi < grid->brickCount(); ++bi) {
      const glm::ivec3 c = grid->coord(bi);
      const glm::ivec3 lo = grid->firstVoxel(c) - 1, hi = grid->lastVoxel(c) + 1;
      for (const glm::ivec3& p : where) {
        if (glm::all(glm::greaterThanEqual(p, lo)) && glm::all(glm::lessThanEqual(p, hi))) {
          expected.push_back(static_cast<std::uint32_t>(bi));
          break;
        }
      }
    }
    EXPECT_EQ(changed, expected) << "trial " << trial;
  }
  auto a = randomVolume(rng, false);
  auto other = std::make_shared<Volume>(
      a->dimensions() + glm::ivec3(1, 0, 0), VoxelFormat::U8,
      std::vector<std::byte>(a->voxelCount() +
                             static_cast<std::size_t>(a->dimensions().y) * a->dimensions().z));
  EXPECT_THROW(changedBricks(*a, *other, *computeBrickStatistics(*a, 8)), Error);
}

TEST(BrickInfo, UpdatedStatisticsEqualAFreshPass) {
  Rng rng{7};
  for (int trial = 0; trial < 10; ++trial) {
    auto a = randomVolume(rng, trial % 2 == 1);
    auto statsA = computeBrickStatistics(*a, 4 + 2 * (trial % 3), trial % 3 == 2 ? 128 : 64);
    std::vector<glm::ivec3> where;
    auto b = perturbed(*a, rng, rng.range(0, 20), where);
    std::vector<std::uint32_t> changed;
    auto updated = updateBrickStatistics(*a, *statsA, *b, changed);
    auto fresh = computeBrickStatistics(*b, statsA->brickSize, statsA->bins);
    EXPECT_EQ(updated->masks, fresh->masks) << "trial " << trial;
    EXPECT_EQ(updated->coarse, fresh->coarse);
    for (std::size_t i = 0; i < fresh->brickCount(); ++i) {
      // Empty bricks hold +inf/-inf; compare the bits.
      EXPECT_EQ(std::memcmp(&updated->minValue[i], &fresh->minValue[i], 4), 0) << i;
      EXPECT_EQ(std::memcmp(&updated->maxValue[i], &fresh->maxValue[i], 4), 0) << i;
    }
    EXPECT_LE(changed.size(), where.size() * 8);  // a voxel lies in at most 8 footprints
  }
  // Another value range renormalises every brick: all are listed.
  auto a = randomVolume(rng, false);
  auto statsA = computeBrickStatistics(*a, 8);
  auto b = std::make_shared<Volume>(a->dimensions(), a->format(),
                                    std::vector<std::byte>(a->data(), a->data() + a->byteSize()));
  b->setValueRange({0.0, 128.0});
  std::vector<std::uint32_t> changed;
  updateBrickStatistics(*a, *statsA, *b, changed);
  EXPECT_EQ(changed.size(), statsA->brickCount());
}
