#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iterator>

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

namespace {
glm::dvec3 centreOf(const Volume& v, glm::ivec3 i) {
  const glm::dvec3 t = (glm::dvec3(i) + 0.5) / glm::dvec3(v.dimensions());
  return glm::dvec3(v.textureToWorld() * glm::dvec4(t, 1.0));
}
std::string nrrdHeader(const std::string& type, const std::string& sizes,
                       const std::string& extra) {
  return "NRRD0004\ntype: " + type +
         "\ndimension: " + std::to_string(std::count(sizes.begin(), sizes.end(), ' ') + 1) +
         "\nsizes: " + sizes + "\n" + extra + "endian: little\nencoding: raw\n\n";
}
}  // namespace

// NRRD's `space:` names the frame of its directions and origin; readVolume places every
// anatomical frame in voxflow's RAS world (docs/conventions.md §8), the reader itself keeps the
// file's frame, and non-anatomical spaces are kept as written.
TEST(VolumeReaders, NrrdSpaceFieldPlacesTheVolumeInVoxflowsWorld) {
  TempDir dir;
  const std::string geometry =
      "space directions: (2,0,0) (0,3,0) (0,0,4)\nspace origin: (10,20,30)\n";
  const std::string data(24, '\1');
  const struct {
    const char* space;
    glm::dvec3 firstVoxel, xStep;
  } cases[] = {{"left-posterior-superior", {-10, -20, 30}, {-2, 0, 0}},
               {"LPS", {-10, -20, 30}, {-2, 0, 0}},
               {"left-anterior-superior", {-10, 20, 30}, {-2, 0, 0}},
               {"right-anterior-superior", {10, 20, 30}, {2, 0, 0}},
               {"scanner-xyz", {10, 20, 30}, {2, 0, 0}},
               {"3D-right-handed", {10, 20, 30}, {2, 0, 0}}};
  for (const auto& c : cases) {
    writeFile(
        dir / "s.nrrd",
        nrrdHeader("uchar", "4 3 2", std::string("space: ") + c.space + "\n" + geometry) + data);
    auto v = io::readVolume(dir / "s.nrrd");
    EXPECT_NEAR(glm::length(centreOf(*v, {0, 0, 0}) - c.firstVoxel), 0.0, 1e-9) << c.space;
    EXPECT_NEAR(glm::length(centreOf(*v, {1, 0, 0}) - centreOf(*v, {0, 0, 0}) - c.xStep), 0.0, 1e-9)
        << c.space;
    // The reader alone gives the file's own frame.
    auto own = io::readNrrdVolume(dir / "s.nrrd");
    EXPECT_NEAR(glm::length(centreOf(*own, {0, 0, 0}) - glm::dvec3(10, 20, 30)), 0.0, 1e-9);
  }
  writeFile(dir / "u.nrrd", nrrdHeader("uchar", "4 3 2", "space: sideways\n" + geometry) + data);
  const std::string m = errorMessage([&] { io::readVolume(dir / "u.nrrd"); });
  EXPECT_NE(m.find("unknown NRRD space"), std::string::npos) << m;
  EXPECT_NE(m.find("u.nrrd:5"), std::string::npos) << m;
  // Written back, a volume in voxflow's world says RAS, and reads back in place.
  auto v = io::readVolume(dir / "s.nrrd");
  writeFile(dir / "lps.nrrd", nrrdHeader("uchar", "4 3 2", "space: LPS\n" + geometry) + data);
  auto lps = io::readVolume(dir / "lps.nrrd");
  io::writeNrrdVolume(*lps, dir / "back.nrrd", false);
  auto back = io::readVolume(dir / "back.nrrd");
  EXPECT_NEAR(glm::length(centreOf(*back, {1, 2, 1}) - centreOf(*lps, {1, 2, 1})), 0.0, 1e-9);
}

// Every NRRD integer type and double read as their values (f32 where voxflow has no such
// type); a 2D image is one slice as thick as its smaller pixel; a per-voxel vector axis is
// refused, never cut to its first component.
TEST(VolumeReaders, NrrdTypesTwoDimensionalImagesAndVectorAxes) {
  TempDir dir;
  auto bytesOf = [](auto... v) {
    std::string s;
    (s.append(reinterpret_cast<const char*>(&v), sizeof v), ...);
    return s;
  };
  struct Case {
    const char* type;
    std::string data;
    VoxelFormat format;
  };
  const Case cases[] = {
      {"int8", bytesOf(std::int8_t{-3}, std::int8_t{5}), VoxelFormat::F32},
      {"int", bytesOf(std::int32_t{-300000}, std::int32_t{5}), VoxelFormat::F32},
      {"uint", bytesOf(std::uint32_t{4000000000u}, std::uint32_t{5}), VoxelFormat::F32},
      {"int64", bytesOf(std::int64_t{-7}, std::int64_t{5}), VoxelFormat::F32},
      {"double", bytesOf(-2.5, 5.0), VoxelFormat::F32},
      {"short", bytesOf(std::int16_t{-9}, std::int16_t{5}), VoxelFormat::I16}};
  const double firsts[] = {-3, -300000, 4000000000.0, -7, -2.5, -9};
  for (std::size_t i = 0; i < std::size(cases); ++i) {
    writeFile(dir / "t.nrrd", nrrdHeader(cases[i].type, "2 1 1", "") + cases[i].data);
    auto v = io::readVolume(dir / "t.nrrd");
    EXPECT_EQ(v->format(), cases[i].format) << cases[i].type;
    EXPECT_FLOAT_EQ(static_cast<float>(v->voxelAsDouble(0)), static_cast<float>(firsts[i]))
        << cases[i].type;
    EXPECT_EQ(v->voxelAsDouble(1), 5.0) << cases[i].type;
  }
  // 2D, with spacings and with space directions.
  writeFile(dir / "flat.nrrd", nrrdHeader("uchar", "3 2", "spacings: 0.5 0.25\n") + "abcdef");
  auto flat = io::readVolume(dir / "flat.nrrd");
  EXPECT_EQ(flat->dimensions(), glm::ivec3(3, 2, 1));
  EXPECT_EQ(flat->spacing(), glm::dvec3(0.5, 0.25, 0.25));
  writeFile(dir / "flat3.nrrd",
            nrrdHeader("uchar", "3 2",
                       "space: RAS\nspace directions: (0,2,0) (0,0,1)\nspace origin: (1,2,3)\n") +
                "abcdef");
  auto oblique = io::readVolume(dir / "flat3.nrrd");
  EXPECT_EQ(oblique->spacing(), glm::dvec3(2, 1, 1));
  EXPECT_NEAR(glm::length(centreOf(*oblique, {0, 0, 0}) - glm::dvec3(1, 2, 3)), 0.0, 1e-9);
  EXPECT_NEAR(glm::length(centreOf(*oblique, {2, 1, 0}) - glm::dvec3(1, 6, 4)), 0.0, 1e-9);
  // A vector axis of three components: refused with what it is.
  writeFile(dir / "rgb.nrrd",
            nrrdHeader("uchar", "3 2 2 1",
                       "space: RAS\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n") +
                std::string(12, 'x'));
  const std::string m = errorMessage([&] { io::readVolume(dir / "rgb.nrrd"); });
  EXPECT_NE(m.find("3 components per voxel"), std::string::npos) << m;
  EXPECT_NE(m.find("'component'"), std::string::npos) << m;
  EXPECT_NE(m.find("rgb.nrrd"), std::string::npos) << m;
  // A leading axis of one value is a scalar volume.
  writeFile(dir / "one.nrrd",
            nrrdHeader("uchar", "1 2 2 1",
                       "space: RAS\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n") +
                std::string(4, 'x'));
  EXPECT_EQ(io::readVolume(dir / "one.nrrd")->dimensions(), glm::ivec3(2, 2, 1));
}

// Several values per voxel become one scalar only as the source's 'component' says: an index
// (its type kept) or the magnitude, from interleaved (first axis) or planar (last axis) NRRD
// components; an index beyond the components, or a choice on a scalar file, is an error.
TEST(VolumeReaders, ComponentsArePickedOrTheirMagnitudeTaken) {
  TempDir dir;
  auto bytesOf = [](const std::vector<std::int16_t>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * 2);
  };
  // 2 x 1 x 1 voxels of (3, 4, 12) and (-6, 8, 0).
  writeFile(dir / "interleaved.nrrd",
            nrrdHeader("short", "3 2 1 1", "space: RAS\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n") +
                bytesOf({3, 4, 12, -6, 8, 0}));
  writeFile(dir / "planar.nrrd",
            nrrdHeader("short", "2 1 1 3", "space: RAS\nspace directions: (1,0,0) (0,1,0) (0,0,1) none\n") +
                bytesOf({3, -6, 4, 8, 12, 0}));
  for (const char* name : {"interleaved.nrrd", "planar.nrrd"}) {
    SCOPED_TRACE(name);
    io::ReadOptions second;
    second.component = io::ComponentChoice::parse("1");
    auto v = io::readVolume(dir / name, second);
    EXPECT_EQ(v->format(), VoxelFormat::I16);
    EXPECT_EQ(v->voxelAsDouble(0), 4.0);
    EXPECT_EQ(v->voxelAsDouble(1), 8.0);
    EXPECT_EQ(v->source().components, 3);
    io::ReadOptions magnitude;
    magnitude.component = io::ComponentChoice::parse("magnitude");
    auto m = io::readVolume(dir / name, magnitude);
    EXPECT_EQ(m->format(), VoxelFormat::F32);
    EXPECT_FLOAT_EQ(static_cast<float>(m->voxelAsDouble(0)), 13.0f);
    EXPECT_FLOAT_EQ(static_cast<float>(m->voxelAsDouble(1)), 10.0f);
    io::ReadOptions beyond;
    beyond.component = io::ComponentChoice::parse("3");
    EXPECT_NE(errorMessage([&] { io::readVolume(dir / name, beyond); }).find("0 to 2"),
              std::string::npos);
  }
  EXPECT_THROW(io::ComponentChoice::parse("red"), Error);
  writeFile(dir / "scalar.nrrd", nrrdHeader("uchar", "2 1 1", "") + "ab");
  io::ReadOptions magnitude;
  magnitude.component = io::ComponentChoice::parse("magnitude");
  EXPECT_NE(errorMessage([&] { io::readVolume(dir / "scalar.nrrd", magnitude); })
                .find("one component"),
            std::string::npos);
}
