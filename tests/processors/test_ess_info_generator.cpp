#include "ess/ess_info_generator.hpp"
#include "processors/processor_test_util.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
class KeepBricks : public Processor {
 public:
  KeepBricks() { addPort(in); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepBricks", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override { info_ = in.require(); }
  DataInport<ess::BrickInfo> in{"brickInfo", ""};
  std::shared_ptr<const ess::BrickInfo> info_;
};
}  // namespace

TEST(ESSInfoGenerator, TransferFunctionChangeReadsNoVoxels) {
  Network net;
  net.add("source", std::make_unique<FixedVolume>(io::generateVolume(
                        io::VolumeGenerator::Strands, {64, 64, 64}, VoxelFormat::U8, 3)));
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  auto& keep = static_cast<KeepBricks&>(net.add("keep", std::make_unique<KeepBricks>()));
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", "keep.brickInfo");
  ess.brickSize.set(8);
  EvaluationContext ctx;
  Evaluator ev(net);
  ev.evaluate(ctx);
  EXPECT_EQ(ess.voxelPasses(), 1);
  const std::size_t before = keep.info_->activeCount;
  EXPECT_GT(before, 0u);
  EXPECT_LT(before, keep.info_->stats->brickCount());  // strands: most bricks are empty
  // A narrower transfer function: fewer active bricks, same statistics, no voxel pass.
  ess.transferFunction.set(
      TransferFunction({{0.0, {1, 1, 1, 0}}, {0.9, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}}));
  const auto rec = ev.evaluate(ctx);
  EXPECT_EQ(rec.ranIdentifiers(), (std::vector<std::string>{"ess", "keep"}));
  EXPECT_EQ(ess.voxelPasses(), 1);
  EXPECT_LT(keep.info_->activeCount, before);
  // A new brick size needs a new pass.
  ess.brickSize.set(16);
  ev.evaluate(ctx);
  EXPECT_EQ(ess.voxelPasses(), 2);
  EXPECT_EQ(keep.info_->stats->gridDims, glm::ivec3(4));
}

TEST(ESSInfoGenerator, RejectsBinsThatAreNotAMultipleOf64) {
  Network net;
  net.add("source", std::make_unique<FixedVolume>(io::generateVolume(
                        io::VolumeGenerator::Noise, {8, 8, 8}, VoxelFormat::U8, 1)));
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  net.add("keep", std::make_unique<KeepBricks>());
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", "keep.brickInfo");
  ess.bins.set(100);
  EvaluationContext ctx;
  try {
    Evaluator(net).evaluate(ctx);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().property, "bins");
  }
  EXPECT_THROW(ess.brickSize.set(2), Error);
}

namespace {
// Reads the flags without keeping the BrickInfo, as a consumer that uploads them would.
class PeekBricks : public Processor {
 public:
  PeekBricks() { addPort(in); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"PeekBricks", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override {
    auto b = in.require();
    buffer = b->active.data();
    flags = b->active;
  }
  DataInport<ess::BrickInfo> in{"brickInfo", ""};
  const void* buffer = nullptr;
  std::vector<std::uint8_t> flags;
};
}  // namespace

TEST(ESSInfoGenerator, ReusesTheFlagBufferWhenNobodyHoldsTheOldFlags) {
  Network net;
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {48, 48, 48}, VoxelFormat::U8, 1);
  net.add("source", std::make_unique<FixedVolume>(vol));
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  auto& peek = static_cast<PeekBricks&>(net.add("peek", std::make_unique<PeekBricks>()));
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", "peek.brickInfo");
  ess.brickSize.set(4);
  EvaluationContext ctx;
  Evaluator ev(net);
  ev.evaluate(ctx);
  const void* first = peek.buffer;
  const TransferFunction narrow({{0.0, {1, 1, 1, 0}}, {0.8, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}});
  ess.transferFunction.set(narrow);
  ev.evaluate(ctx);
  EXPECT_EQ(peek.buffer, first);  // same storage, new contents
  const auto stats = ess::computeBrickStatistics(*vol, 4);
  EXPECT_EQ(peek.flags, ess::activeBricks(*stats, ess::contributesMask(narrow, 64)));
}

namespace {
// A source whose volume the test replaces between evaluations, like frames of a sequence.
class FrameSource : public Processor {
 public:
  FrameSource() { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"FrameSource", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override { out.setData(frame); }
  void show(std::shared_ptr<Volume> v) {
    frame = std::move(v);
    invalidate(InvalidationLevel::Output);
  }
  DataOutport<Volume> out{"volume", ""};
  std::shared_ptr<Volume> frame;
};
}  // namespace

TEST(ESSInfoGenerator, SequenceFramesListTheBricksThatChanged) {
  Network net;
  auto& source = static_cast<FrameSource&>(net.add("source", std::make_unique<FrameSource>()));
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  auto& keep = static_cast<KeepBricks&>(net.add("keep", std::make_unique<KeepBricks>()));
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", "keep.brickInfo");
  ess.brickSize.set(8);
  EvaluationContext ctx;
  Evaluator ev(net);
  auto frame0 = io::generateVolume(io::VolumeGenerator::Blob, {40, 40, 40}, VoxelFormat::U8, 2);
  source.show(frame0);
  ev.evaluate(ctx);
  EXPECT_TRUE(keep.info_->allChanged);  // the first frame: everything is new
  EXPECT_EQ(ess.lastChangedBricks(), 125u);
  // The next frame differs in one voxel inside brick (2, 2, 2), away from its faces.
  auto frame1 = std::make_shared<Volume>(
      frame0->dimensions(), frame0->format(),
      std::vector<std::byte>(frame0->data(), frame0->data() + frame0->byteSize()));
  frame1->setSpacing(frame0->spacing());
  frame1->setValueRange(frame0->valueRange());
  const std::size_t voxel = (20u * 40u + 20u) * 40u + 20u;
  frame1->mutableData()[voxel] = std::byte{255};
  source.show(frame1);
  ev.evaluate(ctx);
  EXPECT_FALSE(keep.info_->allChanged);
  EXPECT_EQ(keep.info_->changedBricks, (std::vector<std::uint32_t>{2u + 5u * (2u + 5u * 2u)}));
  EXPECT_EQ(ess.voxelPasses(), 2);
  // Its statistics and flags are those of a fresh pass over the new frame.
  auto fresh = ess::computeBrickStatistics(*frame1, 8);
  EXPECT_EQ(keep.info_->stats->masks, fresh->masks);
  EXPECT_EQ(keep.info_->active,
            ess::activeBricks(*fresh, ess::contributesMask(ess.transferFunction.get(), 64)));
  // A transfer-function change alone lists no changed bricks.
  ess.transferFunction.set(
      TransferFunction({{0.0, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}}));
  ev.evaluate(ctx);
  EXPECT_TRUE(keep.info_->changedBricks.empty());
  EXPECT_FALSE(keep.info_->allChanged);
  // A frame of another size starts over.
  source.show(io::generateVolume(io::VolumeGenerator::Blob, {24, 40, 40}, VoxelFormat::U8, 2));
  ev.evaluate(ctx);
  EXPECT_TRUE(keep.info_->allChanged);
}
