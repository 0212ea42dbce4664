#pragma once
// CPU-only processors for testing the network, evaluator and workspace code.
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/registry.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::test {

inline std::shared_ptr<Volume> tinyVolume(std::uint8_t value) {
  return std::make_shared<Volume>(glm::ivec3(1), VoxelFormat::U8,
                                  std::vector<std::byte>{std::byte{value}});
}

class MockSource : public Processor {
 public:
  MockSource() {
    addPort(out);
    addProperty(value);
    addProperty(label);
  }
  static const ProcessorInfo& processorInfo() {
    static ProcessorInfo i{"TestSource", "Test Source", "test", "Makes a 1-voxel volume.",
                           false,        false};
    return i;
  }
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext&) override {
    ++runs;
    out.setData(tinyVolume(static_cast<std::uint8_t>(value.get())));
  }
  DataOutport<Volume> out{"out", "volume"};
  IntProperty value{"value", "Value", 1, 0, 255, "voxel value"};
  StringProperty label{"label", "Label", "", "free text"};
  int runs = 0;
};

class MockFilter : public Processor {
 public:
  MockFilter() {
    addPort(in);
    addPort(extra);
    addPort(out);
    addProperty(gain);
  }
  static const ProcessorInfo& processorInfo() {
    static ProcessorInfo i{"TestFilter",          "Test Filter", "test",
                           "Passes a volume on.", false,         false};
    return i;
  }
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext&) override {
    ++runs;
    out.setData(in.require());
  }
  DataInport<Volume> in{"in", "volume"};
  DataInport<Image> extra{"extra", "optional image", true};
  DataOutport<Volume> out{"out", "volume"};
  FloatProperty gain{"gain", "Gain", 1.0, 0.0, 10.0, "gain"};
  int runs = 0;
};

class MockSink : public Processor {
 public:
  MockSink() {
    addPort(in);
    addProperty(gain);
  }
  static const ProcessorInfo& processorInfo() {
    static ProcessorInfo i{"TestSink", "Test Sink", "test", "Consumes volumes.", true, false};
    return i;
  }
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext&) override {
    ++runs;
    received = in.data().size();
  }
  MultiDataInport<Volume> in{"in", "volumes"};
  FloatProperty gain{"gain", "Gain", 1.0, 0.0, 10.0, "gain"};
  int runs = 0;
  std::size_t received = 0;
};

class MockImageSink : public Processor {
 public:
  MockImageSink() { addPort(in); }
  static const ProcessorInfo& processorInfo() {
    static ProcessorInfo i{
        "TestImageSink", "Test Image Sink", "test", "Consumes an image.", true, false};
    return i;
  }
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext&) override {}
  DataInport<Image> in{"in", "image"};
};

inline void registerMockProcessors() {
  auto& r = ProcessorRegistry::instance();
  r.add<MockSource>();
  r.add<MockFilter>();
  r.add<MockSink>();
  r.add<MockImageSink>();
}

}  // namespace voxflow::test
