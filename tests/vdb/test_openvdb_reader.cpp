// The optional vdb module: OpenVDB files written here read back with their geometry, signed
// distances and block ranges; clear errors; and the voxflow program loading the module.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <malloc.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "reader_test_util.hpp"
#include "sparse_on_demand_check.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/vdb/openvdb_reader.hpp"

using namespace voxflow;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() {
  return test::scratchDir("openvdb_test");
}

constexpr float kRadius = 12.0f, kVoxel = 0.5f;
const openvdb::Vec3f kCentre(2.0f, -1.0f, 3.0f);

// An int grid first (to be skipped), then a level-set sphere.
fs::path writeSphere(const std::string& name) {
  openvdb::initialize();
  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(kRadius, kCentre, kVoxel);
  sphere->setName("sphere");
  auto labels = openvdb::Int32Grid::create(0);
  labels->setName("labels");
  labels->tree().setValue(openvdb::Coord(1, 2, 3), 7);
  const fs::path file = tempDir() / name;
  openvdb::io::File(file.string()).write({labels, sphere});
  return file;
}

}  // namespace

TEST(OpenVdbReader, ReadsTheFirstFloatGridWithItsGeometryAndBlockRanges) {
  const fs::path file = writeSphere("sphere.vdb");
  auto v = vdb::readOpenVdbVolume(file);
  ASSERT_EQ(v->format(), VoxelFormat::F32);
  EXPECT_EQ(v->dimensions() % 8, glm::ivec3(0));
  EXPECT_NEAR(v->spacing().y, kVoxel, 1e-9);
  const glm::ivec3 n = v->dimensions();
  const int band = test::expectSignedDistanceSphere(*v, {kCentre.x(), kCentre.y(), kCentre.z()},
                                                    kRadius, kVoxel);
  EXPECT_GT(band, 1000);
  auto blocks = v->representations().get<BlockRanges>();
  ASSERT_NE(blocks, nullptr);
  EXPECT_GT(blocks->storedBlocks, 100u);
  EXPECT_EQ(blocks->source, "OpenVDB leaves");
  // By name too; a missing name lists the grids.
  EXPECT_EQ(vdb::readOpenVdbVolume(file, "sphere")->dimensions(), n);
  try {
    vdb::readOpenVdbVolume(file, "density");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("labels, sphere"), std::string::npos) << e.what();
  }
}

TEST(OpenVdbReader, FilesWithoutFloatGridsAndBrokenFilesGiveOneClearError) {
  openvdb::initialize();
  const fs::path dir = tempDir();
  auto labels = openvdb::Int32Grid::create(0);
  labels->setName("labels");
  labels->tree().setValue(openvdb::Coord(0), 1);
  openvdb::io::File((dir / "ints.vdb").string()).write({labels});
  const fs::path whole = writeSphere("whole.vdb");
  test::writeTruncated(whole, dir / "short.vdb", 0.5);
  std::ofstream(dir / "text.vdb") << "not a vdb file\n";
  auto read = [](const fs::path& f) { vdb::readOpenVdbVolume(f); };
  test::expectReadErrorNamingTheFile(read, dir / "ints.vdb", "float grids");
  for (const char* name : {"short.vdb", "text.vdb", "missing.vdb"}) {
    test::expectReadErrorNamingTheFile(read, dir / name);
  }
}

TEST(OpenVdbReader, TheVoxflowProgramLoadsTheVdbModuleForAVdbFile) {
  const fs::path file = writeSphere("program.vdb");
  const fs::path dir = tempDir();
  const std::string command =
      std::string(VOXFLOW_PROGRAM) + " run " + VOXFLOW_SOURCE_DIR +
      "/workspaces/default.vfw --set source.mode=file --set source.file=" + file.string() +
      " --set eep.imageSize=[48,48] -q -o " + (dir / "out.png").string() + " 2>" +
      (dir / "err.txt").string();
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream err(dir / "err.txt");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(err)), {}), "");
  EXPECT_TRUE(fs::exists(dir / "out.png"));
}

// A 10 KB file whose metadata claims an 8 GB name (found by fuzzing): OpenVDB allocates what it
// claims, so the file is parsed first in a child process bounded by the memory budget, and the
// claim is one error naming the file (voxflow/core/isolated.hpp).
TEST(OpenVdbReader, ADamagedFilesClaimIsBoundedByTheMemoryBudget) {
  const fs::path file =
      fs::path(VOXFLOW_SOURCE_DIR) / "tests/vdb/damaged/metadata-name-length-8gb.vdb";
  test::BudgetScope budget(std::uint64_t{512} << 20);
  test::expectReadErrorNamingTheFile([](const fs::path& f) { vdb::readOpenVdbVolume(f); }, file,
                                     "memory budget");
}

TEST(OpenVdbReader, OnDemandTheTopologyIsReadNowAndEachLeafWhenABoxMeetsIt) {
  // A fog sphere (leaves in its shell, tiles of 1 inside), written with OpenVDB's default
  // compression: read on demand (OpenVDB's delayed loading), a box loads only its leaves.
  openvdb::initialize();
  auto fog = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(kRadius, kCentre, kVoxel);
  openvdb::tools::sdfToFogVolume(*fog);
  fog->setName("fog");
  const fs::path file = tempDir() / "fog.vdb";
  openvdb::io::File(file.string()).write({fog});
  io::ReadOptions options;
  options.onDemand = true;
  const auto whole = vdb::readOpenVdbVolume(file);
  const auto part = vdb::readOpenVdbVolume(file, "", options);
  const openvdb::CoordBBox box = fog->evalActiveVoxelBoundingBox();
  auto floorTo8 = [](int v) { return v >= 0 ? v / 8 * 8 : -((-v + 7) / 8 * 8); };
  const openvdb::Coord lo(floorTo8(box.min().x()), floorTo8(box.min().y()),
                          floorTo8(box.min().z()));
  test::SparseReading reading;
  reading.leafBytes = 512 * sizeof(float);
  reading.leavesStayLoaded = true;
  test::expectSparseOnDemandEqualsWhole(*whole, *part, reading, [&](glm::ivec3 o) {
    return fog->tree().probeConstLeaf(lo.offsetBy(o.x, o.y, o.z)) != nullptr;
  });
  EXPECT_NE(part->regionReader()->describe().find("grid 'fog'"), std::string::npos);
}

// A file whose topology reads but one of whose leaves fails to load (found by fuzzing): OpenVDB's
// delayed load is not exception-safe, and freeing the grid afterwards crashed. Read on demand
// (twice), it is one error naming the file each time. (Read whole, OpenVDB's in-core read takes
// another path through the same bytes and accepts them.)
TEST(OpenVdbReader, ALeafThatFailsItsDelayedLoadIsOneErrorNotACrash) {
  const fs::path file =
      fs::path(VOXFLOW_SOURCE_DIR) / "tests/vdb/damaged/leaf-fails-its-delayed-load.vdb";
  io::ReadOptions options;
  options.onDemand = true;
  auto readAll = [&](const fs::path& f) {
    auto v = vdb::readOpenVdbVolume(f, "", options);
    v->voxelsOf(glm::ivec3(0), v->dimensions());
  };
  test::expectReadErrorNamingTheFile(readAll, file, "cannot be read");
  test::expectReadErrorNamingTheFile(readAll, file, "cannot be read");
  EXPECT_EQ(vdb::readOpenVdbVolume(file)->dimensions(), glm::ivec3(16));
}

// A root table that names one origin twice (the class of damaged file that seeded fuzzing found
// leaking 69 MB a read): OpenVDB 10 stores the second node over the first and loses it, and the
// tree it returns looks sound. The file here is a sound one with its second root child's origin
// overwritten by the first's. Whole or on demand, reading it is one error naming the file, and
// reading it again and again leaves the heap where it was (the parent never parses it).
TEST(OpenVdbReader, ARootTableThatNamesANodeTwiceIsRefusedAndLeaksNothing) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  grid->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
  grid->tree().setValue(openvdb::Coord(4100, 5, 7), 2.0f);  // in the root child at (4096, 0, 0)
  ASSERT_EQ(grid->tree().root().childCount(), 2u);
  grid->setSaveFloatAsHalf(false);
  const fs::path sound = tempDir() / "two-root-children.vdb";
  {
    openvdb::io::File f(sound.string());
    f.setCompression(openvdb::io::COMPRESS_NONE);
    f.write({grid});
  }
  EXPECT_GT(vdb::readOpenVdbVolume(sound)->dimensions().x, 4096);
  std::string bytes;
  {
    std::ifstream in(sound, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::int32_t second[3] = {4096, 0, 0}, first[3] = {0, 0, 0};
  const std::string pattern(reinterpret_cast<const char*>(second), sizeof second);
  const std::size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(pattern, at + 1), std::string::npos) << "the origin is not unique";
  bytes.replace(at, sizeof first, reinterpret_cast<const char*>(first), sizeof first);
  const fs::path damaged = tempDir() / "root-origin-twice.vdb";
  std::ofstream(damaged, std::ios::binary) << bytes;

  io::ReadOptions onDemand;
  onDemand.onDemand = true;
  auto whole = [](const fs::path& f) { vdb::readOpenVdbVolume(f); };
  auto partly = [&](const fs::path& f) { vdb::readOpenVdbVolume(f, "", onDemand); };
  test::expectReadErrorNamingTheFile(whole, damaged, "names twice");
  test::expectReadErrorNamingTheFile(partly, damaged, "names twice");
  const auto inUse = [] {
    const struct mallinfo2 m = mallinfo2();
    return static_cast<std::uint64_t>(m.uordblks) + static_cast<std::uint64_t>(m.hblkhd);
  };
  const std::uint64_t before = inUse();
  for (int i = 0; i < 20; ++i) {
    EXPECT_THROW(vdb::readOpenVdbVolume(damaged), Error);
  }
  // One lost node is over 100 KB: twenty reads that leaked would hold megabytes.
  EXPECT_LT(inUse(), before + (std::uint64_t{1} << 20));
}
