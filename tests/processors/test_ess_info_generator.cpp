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
