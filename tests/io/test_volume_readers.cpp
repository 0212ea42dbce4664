#include <gtest/gtest.h>

#include <cstring>

#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

void writeRaw(const std::filesystem::path& p, std::size_t bytes) {
  std::string data(bytes, '\0');
  for (std::size_t i = 0; i < bytes; ++i) data[i] = static_cast<char>(i * 7);
  writeFile(p, data);
}
}  // namespace

TEST(VolumeReaders, NrrdRawAndGzipRoundTrip) {
  TempDir dir;
  auto v = io::generateVolume(io::VolumeGenerator::Noise, {9, 7, 5}, VoxelFormat::U16, 3);
  v->setSpacing({0.5, 1.0, 2.0});
  for (bool gz : {false, true}) {
    const auto file = dir / (gz ? "v_gz.nrrd" : "v_raw.nrrd");
    io::writeNrrdVolume(*v, file, gz);
    auto back = io::readVolume(file);
    EXPECT_EQ(back->dimensions(), v->dimensions());
    EXPECT_EQ(back->format(), VoxelFormat::U16);
    EXPECT_EQ(std::memcmp(back->data(), v->data(), v->byteSize()), 0);
    EXPECT_NEAR(back->spacing().z, 2.0, 1e-12);
    // Same placement in the world.
    const glm::dvec4 a = v->textureToWorld() * glm::dvec4(0.3, 0.6, 0.9, 1);
    const glm::dvec4 b = back->textureToWorld() * glm::dvec4(0.3, 0.6, 0.9, 1);
    EXPECT_NEAR(glm::length(a - b), 0.0, 1e-9);
  }
}

TEST(VolumeReaders, DetachedNhdrWithBigEndianShorts) {
  TempDir dir;
  const unsigned char raw[] = {0x01, 0x00, 0xFF, 0xFE, 0x00, 0x10, 0x7F, 0xFF};  // big endian
  writeFile(dir / "d.raw", std::string(reinterpret_cast<const char*>(raw), sizeof raw));
  writeFile(dir / "d.nhdr",
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 1\nendian: big\nencoding: raw\n"
            "spacings: 1 2 3\ndata file: d.raw\n");
  auto v = io::readVolume(dir / "d.nhdr");
  EXPECT_EQ(v->format(), VoxelFormat::I16);
  EXPECT_DOUBLE_EQ(v->voxelAsDouble(0), 256.0);
  EXPECT_DOUBLE_EQ(v->voxelAsDouble(1), -2.0);
  EXPECT_DOUBLE_EQ(v->voxelAsDouble(3), 32767.0);
  EXPECT_DOUBLE_EQ(v->spacing().y, 2.0);
}

TEST(VolumeReaders, DatRawPair) {
  TempDir dir;
  writeRaw(dir / "v.raw", 4 * 3 * 2);
  writeFile(dir / "v.dat",
            "RawFile: v.raw\nResolution: 4 3 2\nFormat: UCHAR\nSpacing: 1 1 2\n"
            "ValueRange: 0 100\n");
  auto v = io::readVolume(dir / "v.dat");
  EXPECT_EQ(v->dimensions(), glm::ivec3(4, 3, 2));
  EXPECT_DOUBLE_EQ(v->valueRange().max, 100.0);
  EXPECT_DOUBLE_EQ(v->voxelAsDouble(1), 7.0);
}

TEST(VolumeReaders, RawShorterThanTheHeaderSays) {
  TempDir dir;
  writeRaw(dir / "v.raw", 100);
  writeFile(dir / "v.dat", "RawFile: v.raw\nResolution: 8 8 8\nFormat: UCHAR\n");
  const std::string m = errorMessage([&] { io::readVolume(dir / "v.dat"); });
  EXPECT_NE(
      m.find("'v.raw' holds 100 bytes but the header says 8 x 8 x 8 voxels of u8 = 512 bytes"),
      std::string::npos)
      << m;
  EXPECT_NE(m.find((dir / "v.dat").string()), std::string::npos) << m;
}

TEST(VolumeReaders, OverflowingZeroAndNegativeDimensions) {
  TempDir dir;
  writeRaw(dir / "v.raw", 8);
  writeFile(dir / "big.dat",
            "RawFile: v.raw\nResolution: 4000000000 4000000000 4000000000\nFormat: FLOAT\n");
  std::string m = errorMessage([&] { io::readVolume(dir / "big.dat"); });
  EXPECT_NE(m.find("overflow"), std::string::npos) << m;
  EXPECT_NE(m.find("big.dat:2"), std::string::npos) << m;
  writeFile(dir / "zero.dat", "RawFile: v.raw\nResolution: 8 0 1\nFormat: UCHAR\n");
  m = errorMessage([&] { io::readVolume(dir / "zero.dat"); });
  EXPECT_NE(m.find("must be positive"), std::string::npos) << m;
  writeFile(dir / "neg.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 -2 2\nencoding: raw\n\n");
  m = errorMessage([&] { io::readVolume(dir / "neg.nrrd"); });
  EXPECT_NE(m.find("must be positive"), std::string::npos) << m;
  EXPECT_NE(m.find("neg.nrrd:4"), std::string::npos) << m;
}

TEST(VolumeReaders, ZeroOrNegativeSpacing) {
  TempDir dir;
  writeRaw(dir / "v.raw", 8);
  writeFile(dir / "v.dat", "RawFile: v.raw\nResolution: 2 2 2\nFormat: UCHAR\nSpacing: 1 0 1\n");
  std::string m = errorMessage([&] { io::readVolume(dir / "v.dat"); });
  EXPECT_NE(m.find("spacing must be positive"), std::string::npos) << m;
  EXPECT_NE(m.find("v.dat:4"), std::string::npos) << m;
  writeFile(dir / "n.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 -1 1\n"
            "encoding: raw\n\n" +
                std::string(8, 'x'));
  m = errorMessage([&] { io::readVolume(dir / "n.nrrd"); });
  EXPECT_NE(m.find("spacing must be positive"), std::string::npos) << m;
}

TEST(VolumeReaders, MissingAndMalformedFiles) {
  TempDir dir;
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "none.nrrd"); }).find("not found"),
            std::string::npos);
  writeFile(dir / "v.dat", "RawFile: gone.raw\nResolution: 2 2 2\nFormat: UCHAR\n");
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "v.dat"); }).find("gone.raw' not found"),
            std::string::npos);
  writeFile(dir / "bad.nrrd", "hello\n");
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "bad.nrrd"); }).find("not a NRRD file"),
            std::string::npos);
  writeFile(dir / "t.nrrd", "NRRD0004\ntype: block\ndimension: 3\nsizes: 1 1 1\n\n");
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "t.nrrd"); }).find("unsupported NRRD type"),
            std::string::npos);
  writeFile(dir / "x.vol", "");
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "x.vol"); }).find("unsupported volume file"),
            std::string::npos);
  // Truncated gzip data.
  auto v = io::generateVolume(io::VolumeGenerator::Noise, {16, 16, 16}, VoxelFormat::U8, 1);
  io::writeNrrdVolume(*v, dir / "g.nrrd", true);
  std::string text = readFile(dir / "g.nrrd");
  writeFile(dir / "g.nrrd", text.substr(0, text.size() - 200));
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "g.nrrd"); }).find("gzip data"),
            std::string::npos);
}

TEST(VolumeReaders, ShippedNrrd) {
  auto v = io::readVolume(sourceDir() / "data" / "torus.nrrd");
  EXPECT_EQ(v->dimensions(), glm::ivec3(64, 64, 40));
  EXPECT_NEAR(v->spacing().z, 1.5, 1e-12);
  EXPECT_GT(v->dataRange().max, 150.0);
}
