#include <cstring>
#include <limits>

#include "processors/processor_test_util.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
std::shared_ptr<const Volume> runSource(VolumeSource& s) {
  EvaluationContext ctx;
  s.process(ctx);
  return s.volume.data();
}
}  // namespace

TEST(VolumeSource, GeneratesTheRequestedVolume) {
  VolumeSource s;
  s.generator.set("strands");
  s.dimensions.set({20, 10, 5});
  s.format.set("f32");
  auto v = runSource(s);
  EXPECT_EQ(v->dimensions(), glm::ivec3(20, 10, 5));
  EXPECT_EQ(v->format(), VoxelFormat::F32);
  EXPECT_THROW(s.dimensions.set({0, 10, 5}), Error);
  EXPECT_THROW(s.generator.set("cube"), Error);
}

TEST(VolumeSource, ReadsFilesRelativeToTheWorkspace) {
  TempDir dir;
  writeFile(dir / "w.vfw",
            "voxflow: 1\nprocessors:\n  src:\n    type: VolumeSource\n    properties:\n"
            "      mode: file\n      file: " +
                (sourceDir() / "data" / "torus.nrrd").lexically_relative(dir.path()).string() +
                "\n");
  auto net = loadWorkspace(dir / "w.vfw");
  auto v = runSource(static_cast<VolumeSource&>(net->get("src")));
  EXPECT_EQ(v->dimensions(), glm::ivec3(64, 64, 40));
}

TEST(VolumeSource, MissingFileNamesWorkspaceLineProcessorAndProperty) {
  TempDir dir;
  writeFile(dir / "w.vfw",
            "voxflow: 1\nprocessors:\n  src:\n    type: VolumeSource\n    properties:\n"
            "      mode: file\n      file: nothere.nrrd\n");
  auto net = loadWorkspace(dir / "w.vfw");
  try {
    runSource(static_cast<VolumeSource&>(net->get("src")));
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "w.vfw").string() + ":7"), std::string::npos) << m;
    EXPECT_NE(m.find("processor 'src'"), std::string::npos) << m;
    EXPECT_NE(m.find("property 'file'"), std::string::npos) << m;
    EXPECT_NE(m.find("not found"), std::string::npos) << m;
  }
}

TEST(VolumeSource, NonFiniteVoxelsAreAnErrorOrTransparent) {
  TempDir dir;
  std::vector<float> f(8, 1.0f);
  f[2] = std::numeric_limits<float>::quiet_NaN();
  f[5] = -std::numeric_limits<float>::infinity();
  std::vector<std::byte> bytes(32);
  std::memcpy(bytes.data(), f.data(), 32);
  io::writeNrrdVolume(Volume({2, 2, 2}, VoxelFormat::F32, bytes), dir / "n.nrrd", false);
  VolumeSource s;
  s.mode.set("file");
  s.file.set((dir / "n.nrrd").string());
  try {
    runSource(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("2 voxels are NaN or infinite"), std::string::npos);
    EXPECT_EQ(e.context().property, "nonFinite");
  }
  s.nonFinite.set("transparent");
  auto v = runSource(s);
  EXPECT_TRUE(std::isnan(v->voxelAsDouble(5)));  // Inf became NaN: skipped like NaN
  EXPECT_DOUBLE_EQ(v->dataRange().max, 1.0);
}

TEST(VolumeSource, ValueRangeOverride) {
  VolumeSource s;
  s.dimensions.set({4, 4, 4});
  s.overrideValueRange.set(true);
  s.valueRange.set({10.0, 20.0});
  EXPECT_DOUBLE_EQ(runSource(s)->valueRange().min, 10.0);
  s.valueRange.set({20.0, 10.0});
  EXPECT_THROW(runSource(s), Error);
}

// A volume given in code (Python's ws["source"].volume, VolumeSource::provide): shared, not
// copied; the source's own rules (non-finite voxels, value range) apply to it as to a file's.
TEST(VolumeSource, AVolumeGivenInCodeIsSharedAndFollowsTheSourcesRules) {
  std::vector<float> voxels{0.0f, 1.0f, 2.0f, std::numeric_limits<float>::infinity(),
                            4.0f, 5.0f, 6.0f, 7.0f};
  auto keeper = std::make_shared<int>(0);
  auto given = std::make_shared<Volume>(glm::ivec3(2, 2, 2), VoxelFormat::F32,
                                        reinterpret_cast<const std::byte*>(voxels.data()), keeper);
  given->computeRanges();
  VolumeSource s;
  s.mode.setValue(VolumeSource::Mode::Memory);
  EXPECT_THROW(runSource(s), Error);  // mode memory without a volume given
  s.provide(given);
  EXPECT_EQ(s.mode.value(), VolumeSource::Mode::Memory);
  EXPECT_THROW(runSource(s), Error);  // one infinite voxel: an error, as for a file
  s.nonFinite.set("transparent");
  auto v = runSource(s);
  EXPECT_TRUE(std::isnan(reinterpret_cast<const float*>(v->data())[3]));
  EXPECT_TRUE(std::isinf(voxels[3]));  // into a copy: the caller's voxels are not changed
  s.nonFinite.set("error");
  voxels[3] = 3.0f;
  s.provide(std::make_shared<Volume>(glm::ivec3(2, 2, 2), VoxelFormat::F32,
                                     reinterpret_cast<const std::byte*>(voxels.data()), keeper));
  std::const_pointer_cast<Volume>(s.provided())->computeRanges();
  v = runSource(s);
  EXPECT_EQ(v->data(), reinterpret_cast<const std::byte*>(voxels.data()));  // shared
  s.overrideValueRange.set(true);
  s.valueRange.set({-1.0, 9.0});
  v = runSource(s);
  EXPECT_DOUBLE_EQ(v->valueRange().max, 9.0);
  EXPECT_DOUBLE_EQ(s.provided()->valueRange().max, 7.0);  // the given volume is not changed
  // Only NaN: nothing to render, whatever nonFinite says.
  std::vector<float> nan(8, std::numeric_limits<float>::quiet_NaN());
  auto allNan = std::make_shared<Volume>(glm::ivec3(2, 2, 2), VoxelFormat::F32,
                                         reinterpret_cast<const std::byte*>(nan.data()), keeper);
  allNan->computeRanges();
  s.provide(allNan);
  s.nonFinite.set("transparent");
  try {
    runSource(s);
    FAIL() << "an all-NaN volume rendered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("all 8 voxels"), std::string::npos) << e.what();
  }
}
