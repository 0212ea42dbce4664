#include <cstring>

#include "processors/processor_test_util.hpp"
#include "sources/volume_sequence_source.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

class KeepVolume : public Processor {
 public:
  KeepVolume() { addPort(in); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepVolume", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override { volume = in.require(); }
  DataInport<Volume> in{"volume", ""};
  std::shared_ptr<const Volume> volume;
};

struct Rig {
  Network net;
  VolumeSequenceSource* source;
  KeepVolume* keep;
  Rig() {
    source = static_cast<VolumeSequenceSource*>(
        &net.add("source", std::make_unique<VolumeSequenceSource>()));
    keep = static_cast<KeepVolume*>(&net.add("keep", std::make_unique<KeepVolume>()));
    net.connect("source.volume", "keep.volume");
  }
  std::shared_ptr<const Volume> at(int frame) {
    source->frame.set(frame);
    EvaluationContext ctx;
    Evaluator(net).evaluate(ctx);
    return keep->volume;
  }
};

bool sameVoxels(const Volume& a, const Volume& b) {
  return a.byteSize() == b.byteSize() && std::memcmp(a.data(), b.data(), a.byteSize()) == 0;
}

}  // namespace

TEST(VolumeSequenceSource, GeneratedFramesGrowAndAreDeterministic) {
  Rig rig;
  rig.source->dimensions.set({32, 32, 32});
  rig.source->frameCount.set(6);
  auto f0 = rig.at(0);
  auto f5 = rig.at(5);
  EXPECT_FALSE(sameVoxels(*f0, *f5));
  auto count = [](const Volume& v) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < v.voxelCount(); ++i) n += v.voxelAsDouble(i) > 0.0;
    return n;
  };
  EXPECT_LT(count(*f0) * 4, count(*f5));  // the blob expands
  EXPECT_GT(count(*f0), 0u);
  EXPECT_TRUE(sameVoxels(*rig.at(0), *f0));  // the same frame again: the same voxels
  // The corners stay empty in every frame: the front never reaches them.
  EXPECT_EQ(f5->voxelAsDouble(0), 0.0);
  try {
    rig.at(6);
    FAIL() << "frame 6 of 6";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("past the sequence's last frame (5)"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.context().property, "frame");
  }
}

TEST(VolumeSequenceSource, ReadsNumberedFilesAndFolders) {
  TempDir dir;
  std::vector<std::shared_ptr<Volume>> frames;
  std::filesystem::create_directories(dir / "frames");
  for (int f = 0; f < 3; ++f) {
    frames.push_back(io::generateSequenceFrame(io::SequenceGenerator::ExpandingBlob, {12, 10, 8},
                                               VoxelFormat::U8, f, 3, 4));
    char name[32];
    std::snprintf(name, sizeof name, "t_%03d.nrrd", f * 5);  // 0, 5, 10: sorted by number
    io::writeNrrdVolume(*frames.back(), dir / "frames" / name, false);
  }
  writeFile(dir / "frames" / "notes.txt", "not a frame");
  // Numbers 0, 5, 10: a gap is an error naming the missing frames unless missingFrames: skip
  // (a folder's files are frames by name, no numbers to miss).
  {
    Rig rig;
    rig.source->mode.set("files");
    rig.source->files.set((dir / "frames" / "t_%03d.nrrd").string());
    const std::string m = errorMessage([&] { rig.source->frames(); });
    EXPECT_NE(m.find("frame 1 to 4 of the pattern t_%03d.nrrd is missing"), std::string::npos) << m;
    EXPECT_NE(m.find("'t_000.nrrd' and 't_005.nrrd'"), std::string::npos) << m;
    EXPECT_NE(m.find("missingFrames: skip"), std::string::npos) << m;
  }
  for (const std::string& spec :
       {(dir / "frames" / "t_%03d.nrrd").string(), (dir / "frames").string()}) {
    Rig rig;
    rig.source->mode.set("files");
    rig.source->missingFrames.set("skip");
    rig.source->files.set(spec);
    EXPECT_EQ(rig.source->frames(), 3) << spec;
    for (int f = 0; f < 3; ++f)
      EXPECT_TRUE(sameVoxels(*rig.at(f), *frames[static_cast<std::size_t>(f)])) << spec;
  }
  // Two files with one number (t_5 and t_005) are an error either way.
  io::writeNrrdVolume(*frames[0], dir / "frames" / "t_5.nrrd", false);
  const std::string twice =
      errorMessage([&] { io::sequenceFramePaths(dir / "frames" / "t_%d.nrrd", true); });
  EXPECT_NE(twice.find("frame number 5 matches two files"), std::string::npos) << twice;
  EXPECT_THROW(io::sequenceFramePaths(dir / "frames" / "t_%d_%d.nrrd"), Error);
  EXPECT_THROW(io::sequenceFramePaths(dir / "frames" / "none_%d.nrrd"), Error);
  EXPECT_THROW(io::sequenceFramePaths(dir / "frames" / "plain.nrrd"), Error);
  std::filesystem::create_directories(dir / "empty");
  EXPECT_THROW(io::sequenceFramePaths(dir / "empty"), Error);
}
