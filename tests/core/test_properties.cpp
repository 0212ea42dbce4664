#include <gtest/gtest.h>

#include "voxflow/core/processor.hpp"

using namespace voxflow;

namespace {
class Dummy : public Processor {
 public:
  Dummy() {
    addProperty(count);
    addProperty(opt);
  }
  static const ProcessorInfo& processorInfo() {
    static ProcessorInfo i{"Dummy", "Dummy", "test", "A test processor.", false, false};
    return i;
  }
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext&) override {}
  IntProperty count{"count", "Count", 3, 1, 10, "help"};
  OptionProperty opt{"opt", "Opt",  {{"a", ""}, {"b", ""}},
                     "a",   "help", InvalidationLevel::Resources};
};
}  // namespace

TEST(Properties, DefaultsAndRanges) {
  IntProperty p("n", "N", 5, 0, 10, "help");
  EXPECT_EQ(p.get(), 5);
  EXPECT_TRUE(p.isDefault());
  p.set(7);
  EXPECT_FALSE(p.isDefault());
  EXPECT_THROW(p.set(11), Error);
  EXPECT_EQ(p.get(), 7);
  EXPECT_EQ(p.constraints(), "[0, 10]");
  p.resetToDefault();
  EXPECT_EQ(p.get(), 5);
}

TEST(Properties, WrongTypeNamesLineAndProperty) {
  FloatProperty p("rate", "Rate", 1.0, 0.0, 2.0, "help");
  const YAML::Node n = YAML::Load("a: 1\nb: abc\n")["b"];
  try {
    p.fromYaml(n, {"", "ws.vfw"});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().line, 2);
    EXPECT_EQ(e.context().property, "rate");
    EXPECT_NE(std::string(e.what()).find("expected a number"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ws.vfw:2"), std::string::npos) << e.what();
  }
}

TEST(Properties, OutOfRangeAndNaNRejected) {
  FloatProperty p("rate", "Rate", 1.0, 0.0, 2.0, "help");
  EXPECT_THROW(p.fromYaml(YAML::Load("3.5")), Error);
  EXPECT_THROW(p.fromYaml(YAML::Load(".nan")), Error);
  EXPECT_DOUBLE_EQ(p.get(), 1.0);  // unchanged after a rejected value
  IntVec2Property v("size", "Size", glm::ivec2(4), glm::ivec2(1), glm::ivec2(8), "help");
  EXPECT_THROW(v.fromYaml(YAML::Load("[1, 2, 3]")), Error);
  EXPECT_THROW(v.fromYaml(YAML::Load("[0, 2]")), Error);
  v.fromYaml(YAML::Load("[2, 8]"));
  EXPECT_EQ(v.get(), glm::ivec2(2, 8));
}

TEST(Properties, OptionsAndColour) {
  OptionProperty o("o", "O", {{"x", ""}, {"y", ""}}, "x", "help");
  EXPECT_THROW(o.set("z"), Error);
  o.set("y");
  EXPECT_EQ(o.get(), "y");
  ColorProperty c("c", "C", glm::dvec4(1.0), "help");
  EXPECT_THROW(c.fromYaml(YAML::Load("[1, 1, 1.5, 1]")), Error);
  EXPECT_EQ(c.typeName(), "colour");
}

TEST(Properties, TransferFunctionAndCameraCodecs) {
  TransferFunctionProperty tf("tf", "TF", TransferFunction{}, "help");
  tf.fromYaml(YAML::Load("[{value: 0.5, color: [1, 0, 0, 0.5]}, {value: 0, color: [0, 0, 0, 0]}]"));
  ASSERT_EQ(tf.get().points().size(), 2u);
  EXPECT_DOUBLE_EQ(tf.get().points()[0].value, 0.0);  // sorted
  EXPECT_THROW(tf.fromYaml(YAML::Load("[{value: 1.5, color: [1, 0, 0, 1]}]")), Error);
  EXPECT_THROW(tf.fromYaml(YAML::Load("[{value: 0.5}]")), Error);

  CameraProperty cam("camera", "Camera", Camera{}, "help");
  cam.fromYaml(YAML::Load("{lookFrom: [0, 0, 5], fovY: 45}"));
  EXPECT_DOUBLE_EQ(cam.get().fovY, 45.0);
  EXPECT_THROW(cam.fromYaml(YAML::Load("{lookFrom: [0, 0, 0]}")), Error);  // == lookTo
  EXPECT_THROW(cam.fromYaml(YAML::Load("{fovY: 0}")), Error);
  EXPECT_THROW(cam.fromYaml(YAML::Load("{near: 2, far: 1}")), Error);
  EXPECT_THROW(cam.fromYaml(YAML::Load("{up: [0, 0, 1], lookFrom: [0, 0, 3]}")), Error);
  EXPECT_THROW(cam.fromYaml(YAML::Load("{zoom: 2}")), Error);
  // Round trip through YAML.
  CameraProperty cam2("camera", "Camera", Camera{}, "help");
  cam2.fromYaml(cam.toYaml());
  EXPECT_EQ(cam.get(), cam2.get());
}

TEST(Properties, ChangesInvalidateOwnerAtTheirLevel) {
  Dummy d;
  d.setValid();
  EXPECT_EQ(d.invalidationLevel(), InvalidationLevel::Valid);
  d.count.set(4);
  EXPECT_EQ(d.invalidationLevel(), InvalidationLevel::Output);
  d.setValid();
  d.count.set(4);  // same value: no invalidation
  EXPECT_EQ(d.invalidationLevel(), InvalidationLevel::Valid);
  d.opt.set("b");
  EXPECT_EQ(d.invalidationLevel(), InvalidationLevel::Resources);
}

TEST(Properties, FilePathsAreRelativeToTheWorkspace) {
  FilePathProperty f("file", "File", FilePathProperty::Mode::Input, {".nrrd"}, "help");
  f.fromYaml(YAML::Load("data/x.nrrd"), {"/tmp/ws", "/tmp/ws/a.vfw"});
  EXPECT_EQ(f.get(), "/tmp/ws/data/x.nrrd");
  EXPECT_EQ(f.toYaml({"/tmp/ws", ""}).Scalar(), "data/x.nrrd");
  EXPECT_EQ(f.toYaml({"/tmp/other", ""}).Scalar(), "../ws/data/x.nrrd");
  EXPECT_THROW(f.fromYaml(YAML::Load("x.png")), Error);  // wrong extension
  EXPECT_EQ(f.origin().file, "/tmp/ws/a.vfw");
  EXPECT_EQ(f.origin().line, 1);
}
