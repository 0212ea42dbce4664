// Reading a volume in parts (voxflow/io/region_reading.hpp): each format that stores plain
// voxels reads any box straight from its file, equal to the whole read; the others are read
// whole. The NIfTI cases are in test_nifti_ccp4.cpp, with that file's NIfTI writer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "reader_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::test {

namespace fs = std::filesystem;

namespace {

// The value of voxel `i` of `bytes` in `f`, infinity read as NaN.
double valueAt(const std::vector<std::byte>& bytes, VoxelFormat f, std::size_t i) {
  Volume one(glm::ivec3(1), f,
             std::vector<std::byte>(
                 bytes.begin() + static_cast<std::ptrdiff_t>(i * bytesPerVoxel(f)),
                 bytes.begin() + static_cast<std::ptrdiff_t>((i + 1) * bytesPerVoxel(f))));
  const double v = one.voxelAsDouble(0);
  return std::isinf(v) ? std::numeric_limits<double>::quiet_NaN() : v;
}

void expectSameVoxels(const std::vector<std::byte>& a, const std::vector<std::byte>& b,
                      VoxelFormat f, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  int wrong = 0;
  for (std::size_t i = 0; i < a.size() / bytesPerVoxel(f); ++i) {
    const double x = valueAt(a, f, i), y = valueAt(b, f, i);
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) ++wrong;
  }
  EXPECT_EQ(wrong, 0) << what;
}

template <class T>
void put(std::string& out, T v, bool bigEndian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (bigEndian) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

}  // namespace

void expectOnDemandEqualsWhole(const fs::path& file, bool plain) {
  SCOPED_TRACE(file.filename().string());
  const auto whole = io::readVolume(file);
  io::ReadOptions options;
  options.onDemand = true;
  const auto part = io::readVolume(file, options);
  ASSERT_EQ(part->readsOnDemand(), plain);
  ASSERT_EQ(part->regionReader() != nullptr, plain);
  EXPECT_EQ(part->dimensions(), whole->dimensions());
  EXPECT_EQ(part->format(), whole->format());
  EXPECT_EQ(part->spacing(), whole->spacing());
  EXPECT_EQ(part->modelMatrix(), whole->modelMatrix());
  if (!plain) {
    expectSameVoxels(part->voxelsOf(glm::ivec3(0), part->dimensions()),
                     whole->voxelsOf(glm::ivec3(0), whole->dimensions()), whole->format(), "whole");
    return;
  }
  const glm::ivec3 d = whole->dimensions();
  const VoxelFormat f = whole->format();
  // Boxes of whole slices, of whole rows, of row fragments, one voxel, and one clamped.
  const std::vector<std::pair<glm::ivec3, glm::ivec3>> boxes = {
      {glm::ivec3(0, 0, d.z / 2), glm::ivec3(d.x, d.y, d.z)},
      {glm::ivec3(0, 1, 0), glm::ivec3(d.x, d.y - 1, 2)},
      {d / 3, d - d / 4},
      {glm::ivec3(d.x - 1, 0, d.z - 1), d},
      {glm::ivec3(-5, 1, 1), glm::ivec3(2, 2, d.z + 7)}};
  std::uint64_t asked = 0;
  for (const auto& [lo, hi] : boxes) {
    const auto a = part->voxelsOf(lo, hi);
    asked += a.size();
    expectSameVoxels(a, whole->voxelsOf(lo, hi), f, "a box");
  }
  EXPECT_EQ(part->bytesReadOnDemand(), asked) << "only the boxes asked for are read";
  EXPECT_TRUE(part->readsOnDemand()) << "voxelsOf keeps nothing";
  // Ranges from two halves of the block layers, merged as the ranks merge them.
  io::RangeSummary s = summaryInTwoHalves(*part);
  const BlockRanges blocks = s.blocks;
  io::applySummary(*part, std::move(s));
  EXPECT_EQ(part->dataRange(), whole->dataRange());
  EXPECT_EQ(part->valueRange(), whole->valueRange());
  EXPECT_EQ(part->nonFiniteCount(), whole->nonFiniteCount());
  int outside = 0;
  for (int z = 0; z < d.z; ++z) {
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const double v = whole->voxelAsDouble(x, y, z);
        if (!std::isfinite(v)) continue;
        const std::size_t b =
            (static_cast<std::size_t>(z / 8) * blocks.gridDims.y + y / 8) * blocks.gridDims.x +
            x / 8;
        if (!(blocks.minValue[b] <= v && v <= blocks.maxValue[b])) ++outside;
      }
    }
  }
  EXPECT_EQ(outside, 0) << "voxels outside their block's range";
  // A resident box stays; data() reads the rest, and then the volume is whole.
  part->makeResident(d / 4, d / 2);
  const std::uint64_t before = part->bytesReadOnDemand();
  part->makeResident(d / 4 + 1, d / 2 - 1);
  EXPECT_EQ(part->bytesReadOnDemand(), before) << "a box inside a resident one is not read again";
  expectSameVoxels(part->voxelsOf(d / 4, d / 2), whole->voxelsOf(d / 4, d / 2), f, "resident");
  EXPECT_EQ(part->bytesReadOnDemand(), before) << "a resident box is copied, not read";
  ASSERT_NE(part->data(), nullptr);
  EXPECT_FALSE(part->readsOnDemand());
  expectSameVoxels(part->voxelsOf(glm::ivec3(0), d), whole->voxelsOf(glm::ivec3(0), d), f, "all");
}

TEST(RegionReading, NrrdRawAttachedDetachedAndSkippedReadByBox) {
  const fs::path dir = scratchDir("region_reading");
  const glm::ivec3 d(13, 7, 19);  // odd sizes: partial blocks on every axis
  const std::size_t n = static_cast<std::size_t>(d.x) * d.y * d.z;
  // Attached, big-endian int16, three junk bytes skipped.
  std::string data;
  for (std::size_t i = 0; i < n; ++i) {
    put<std::int16_t>(data, static_cast<std::int16_t>(static_cast<int>(i * 37 % 2001) - 1000),
                      true);
  }
  std::ofstream(dir / "attached.nrrd", std::ios::binary)
      << "NRRD0004\ntype: short\ndimension: 3\nsizes: 13 7 19\nendian: big\nencoding: raw\n"
         "byte skip: 3\nspacings: 0.5 1 2\n\nxyz"
      << data;
  expectOnDemandEqualsWhole(dir / "attached.nrrd");
  // Detached, little-endian float with infinities and NaN, placed by its tail (byte skip -1).
  std::string floats = "leading bytes of another format";
  for (std::size_t i = 0; i < n; ++i) {
    float v = static_cast<float>(std::sin(static_cast<double>(i)) * 1e4);
    if (i % 97 == 5) v = std::numeric_limits<float>::infinity();
    if (i % 89 == 3) v = std::numeric_limits<float>::quiet_NaN();
    put<float>(floats, v, false);
  }
  std::ofstream(dir / "detached.raw", std::ios::binary) << floats;
  writeFile(dir / "detached.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 13 7 19\nencoding: raw\nendian: little\n"
            "byte skip: -1\ndata file: detached.raw\nspace directions: (1,0,0) (0,2,0) "
            "(0,0.5,1)\nspace origin: (3,4,5)\n");
  expectOnDemandEqualsWhole(dir / "detached.nhdr");
  // Unsigned 8 bits, written by voxflow; gzip and several components cannot be read in parts.
  const auto blob = io::generateVolume(io::VolumeGenerator::Blob, d, VoxelFormat::U8, 3);
  io::writeNrrdVolume(*blob, dir / "u8.nrrd", false);
  expectOnDemandEqualsWhole(dir / "u8.nrrd");
  io::writeNrrdVolume(*blob, dir / "gzip.nrrd", true);
  expectOnDemandEqualsWhole(dir / "gzip.nrrd", false);
  std::string pairs;
  for (std::size_t i = 0; i < 2 * n; ++i) pairs.push_back(static_cast<char>(i % 251));
  std::ofstream(dir / "two.nrrd", std::ios::binary)
      << "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 2 13 7 19\nkinds: vector domain domain "
         "domain\nencoding: raw\n\n"
      << pairs;
  EXPECT_FALSE(io::readVolume(dir / "two.nrrd", {io::ComponentChoice::parse("1"), "", true})
                   ->readsOnDemand());
}

TEST(RegionReading, DatRawBigEndianKeepsItsStatedRanges) {
  const fs::path dir = scratchDir("region_reading");
  const glm::ivec3 d(9, 17, 11);
  std::string raw;
  for (int i = 0; i < d.x * d.y * d.z; ++i) {
    put<std::uint16_t>(raw, static_cast<std::uint16_t>(i * 911 % 65536), true);
  }
  std::ofstream(dir / "big.raw", std::ios::binary) << raw;
  writeFile(dir / "big.dat",
            "RawFile: big.raw\nResolution: 9 17 11\nFormat: USHORT\nByteOrder: BigEndian\n"
            "Spacing: 1 1 3\nValueRange: 100 60000\n");
  expectOnDemandEqualsWhole(dir / "big.dat");
  io::ReadOptions options;
  options.onDemand = true;
  const auto part = io::readVolume(dir / "big.dat", options);
  io::applySummary(*part, io::summariseBlockLayers(*part, 8, 0, 2));
  EXPECT_EQ(part->valueRange(), (ValueRange{100, 60000})) << "the header's range wins";
}

TEST(RegionReading, ReadAndDiscardKeepsOnlyTheBoxesOfAFileReadWhole) {
  // A gzip NRRD cannot be read in parts: read whole, then each box decodes it again and keeps
  // only the box. Same voxels, ranges and geometry as the whole read, block ranges attached.
  const fs::path dir = scratchDir("region_reading");
  auto blob = io::generateVolume(io::VolumeGenerator::Blob, {21, 14, 17}, VoxelFormat::U16, 9);
  blob->setSpacing({0.5, 1.0, 2.0});
  io::writeNrrdVolume(*blob, dir / "discard.nrrd", true);
  const auto whole = io::readVolume(dir / "discard.nrrd");
  io::ReadOptions options;
  options.onDemand = true;
  auto read = io::readVolume(dir / "discard.nrrd", options);
  ASSERT_FALSE(read->readsOnDemand());
  const auto part = io::readAndDiscard(dir / "discard.nrrd", options, std::move(read));
  ASSERT_TRUE(part->readsOnDemand());
  ASSERT_TRUE(part->regionReader()->readsWholeFile());
  EXPECT_EQ(part->dataRange(), whole->dataRange());
  EXPECT_EQ(part->valueRange(), whole->valueRange());
  EXPECT_EQ(part->modelMatrix(), whole->modelMatrix());
  EXPECT_EQ(part->source().format, "NRRD");
  ASSERT_TRUE(part->representations().get<BlockRanges>());
  const glm::ivec3 lo(3, 2, 5), hi(19, 9, 16);
  part->makeResident(lo, hi);
  expectSameVoxels(part->voxelsOf(lo, hi), whole->voxelsOf(lo, hi), VoxelFormat::U16, "box");
  EXPECT_EQ(part->bytesReadOnDemand(), part->voxelsOf(lo, hi).size());
  expectSameVoxels(part->voxelsOf(glm::ivec3(0), whole->dimensions()),
                   whole->voxelsOf(glm::ivec3(0), whole->dimensions()), VoxelFormat::U16, "all");
}

TEST(RegionReading, ShortFilesFailWhenOpenedNotWhenABoxIsRead) {
  const fs::path dir = scratchDir("region_reading");
  const auto blob =
      io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U16, 3);
  io::writeNrrdVolume(*blob, dir / "whole.nrrd", false);
  writeTruncated(dir / "whole.nrrd", dir / "short.nrrd", 0.8);
  io::ReadOptions options;
  options.onDemand = true;
  expectReadErrorNamingTheFile([&](const fs::path& f) { io::readVolume(f, options); },
                               dir / "short.nrrd", "bytes");
}

}  // namespace voxflow::test
