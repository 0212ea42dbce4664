#include <gtest/gtest.h>

#include <cstring>

#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;

namespace {
std::uint64_t checksum(const Volume& v) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < v.byteSize(); ++i) {
    h = (h ^ std::to_integer<std::uint64_t>(v.data()[i])) * 1099511628211ULL;
  }
  return h;
}
double emptyFraction(const Volume& v, double threshold) {
  std::size_t empty = 0;
  for (std::size_t i = 0; i < v.voxelCount(); ++i) empty += v.voxelAsDouble(i) <= threshold;
  return static_cast<double>(empty) / static_cast<double>(v.voxelCount());
}
}  // namespace

TEST(VolumeGenerators, DeterministicPerSeed) {
  for (const std::string& name : io::volumeGeneratorNames()) {
    const auto g = io::volumeGeneratorFromString(name);
    auto a = io::generateVolume(g, {20, 18, 16}, VoxelFormat::U8, 5);
    auto b = io::generateVolume(g, {20, 18, 16}, VoxelFormat::U8, 5);
    EXPECT_EQ(checksum(*a), checksum(*b)) << name;
    if (g != io::VolumeGenerator::SphereShell) {
      auto c = io::generateVolume(g, {20, 18, 16}, VoxelFormat::U8, 6);
      EXPECT_NE(checksum(*a), checksum(*c)) << name;
    }
  }
}

TEST(VolumeGenerators, AnySizeAndFormat) {
  for (VoxelFormat f : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::I16, VoxelFormat::F32}) {
    auto v = io::generateVolume(io::VolumeGenerator::Blob, {7, 1, 3}, f, 1);
    EXPECT_EQ(v->voxelCount(), 21u);
    EXPECT_EQ(v->format(), f);
  }
  auto one = io::generateVolume(io::VolumeGenerator::Strands, {1, 1, 1}, VoxelFormat::U8, 1);
  EXPECT_EQ(one->voxelCount(), 1u);
  EXPECT_THROW(io::generateVolume(io::VolumeGenerator::Noise, {0, 4, 4}, VoxelFormat::U8, 1),
               Error);
}

TEST(VolumeGenerators, CharactersMatchTheirDescription) {
  auto strands = io::generateVolume(io::VolumeGenerator::Strands, {96, 96, 96}, VoxelFormat::U8, 1);
  EXPECT_GT(emptyFraction(*strands, 10), 0.9);    // thin strands: mostly empty
  EXPECT_LT(emptyFraction(*strands, 10), 0.995);  // ... but not empty
  auto blob = io::generateVolume(io::VolumeGenerator::Blob, {48, 48, 48}, VoxelFormat::U8, 1);
  EXPECT_LT(emptyFraction(*blob, 10), 0.7);  // dense
  std::size_t inner = 0, innerFull = 0;      // and solid inside
  for (int z = 0; z < 48; ++z)
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const glm::dvec3 p = (glm::dvec3(x, y, z) + 0.5) / 24.0 - 1.0;
        if (glm::length(p) > 0.4) continue;
        ++inner;
        innerFull += blob->voxelAsDouble(x, y, z) > 10;
      }
  EXPECT_GT(static_cast<double>(innerFull) / static_cast<double>(inner), 0.99);
  auto shell =
      io::generateVolume(io::VolumeGenerator::SphereShell, {48, 48, 48}, VoxelFormat::U8, 1);
  EXPECT_GT(emptyFraction(*shell, 10), 0.6);
  EXPECT_DOUBLE_EQ(shell->valueRange().max, 255.0);  // nominal range, size-independent TF
  EXPECT_GT(shell->dataRange().max, 200.0);
}
