#include <gtest/gtest.h>

#include "core/mock_processors.hpp"
#include "test_util.hpp"
#include "voxflow/core/workspace.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

const char* kWorkspace = R"(voxflow: 1
processors:
  src:
    type: TestSource
    properties:
      value: 7
      label: "hello: world"
  filter:
    type: TestFilter
    properties:
      gain: 0.1
  sink:
    type: TestSink
connections:
  - src.out -> filter.in
  - filter.out -> sink.in
links:
  - filter.gain <-> sink.gain
)";

// Compares YAML trees; numbers compare by value so formatting does not matter.
bool sameYaml(const YAML::Node& a, const YAML::Node& b) {
  if (a.Type() != b.Type()) return false;
  if (a.IsScalar()) {
    double x, y;
    if (YAML::convert<double>::decode(a, x) && YAML::convert<double>::decode(b, y)) return x == y;
    return a.Scalar() == b.Scalar();
  }
  if (a.IsSequence()) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!sameYaml(a[i], b[i])) return false;
    }
    return true;
  }
  if (a.IsMap()) {
    if (a.size() != b.size()) return false;
    for (const auto& kv : a) {
      const YAML::Node other = b[kv.first.Scalar()];
      if (!other || !sameYaml(kv.second, other)) return false;
    }
    return true;
  }
  return true;
}

Error loadError(const std::string& text, const std::string& file = "/ws/test.vfw") {
  try {
    parseWorkspace(text, file);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected an error for:\n" << text;
  return Error("none");
}

}  // namespace

class Workspace : public ::testing::Test {
 protected:
  void SetUp() override { registerMockProcessors(); }
};

TEST_F(Workspace, LoadsProcessorsConnectionsAndLinks) {
  auto net = parseWorkspace(kWorkspace, "/ws/test.vfw");
  ASSERT_EQ(net->processors().size(), 3u);
  EXPECT_EQ(net->connections().size(), 2u);
  EXPECT_EQ(net->links().size(), 1u);
  auto& sink = static_cast<MockSink&>(net->get("sink"));
  EXPECT_DOUBLE_EQ(sink.gain.get(), 0.1);  // taken over through the link
  EXPECT_EQ(static_cast<MockSource&>(net->get("src")).label.get(), "hello: world");
}

TEST_F(Workspace, SaveOfLoadIsTheSameWorkspace) {
  auto net = parseWorkspace(kWorkspace, "/ws/test.vfw");
  const std::string saved = serializeWorkspace(*net, "/ws");
  EXPECT_TRUE(sameYaml(YAML::Load(kWorkspace), YAML::Load(saved))) << saved;
  // And it is a fixed point.
  auto again = parseWorkspace(saved, "/ws/test.vfw");
  EXPECT_EQ(serializeWorkspace(*again, "/ws"), saved);
}

TEST_F(Workspace, ShippedWorkspacesRoundTrip) {
  registerMockProcessors();
  for (const char* name : {"default.vfw", "nrrd.vfw"}) {
    const auto file = sourceDir() / "workspaces" / name;
    const std::string text = readFile(file);
    // Hand-written workspaces may spell out defaults, which save() leaves out: compare what
    // they mean (every property's value, the connections and links) and the fixed point.
    auto net = parseWorkspace(text, file);
    const std::string saved = serializeWorkspace(*net, file.parent_path());
    auto again = parseWorkspace(saved, file);
    ASSERT_EQ(again->processors().size(), net->processors().size());
    for (std::size_t i = 0; i < net->processors().size(); ++i) {
      const Processor& a = *net->processors()[i];
      const Processor& b = *again->processors()[i];
      EXPECT_EQ(a.identifier(), b.identifier());
      for (const Property* p : a.properties()) {
        EXPECT_TRUE(sameYaml(p->toYaml(), b.property(p->identifier())->toYaml()))
            << name << ": " << a.identifier() << "." << p->identifier();
      }
    }
    EXPECT_EQ(again->connections().size(), net->connections().size());
    EXPECT_EQ(again->links().size(), net->links().size());
    EXPECT_EQ(serializeWorkspace(*again, file.parent_path()), saved) << name;
  }
}

TEST_F(Workspace, UnknownProcessorTypeNamesFileLineAndProcessor) {
  const Error e = loadError("voxflow: 1\nprocessors:\n  a:\n    type: Nope\n");
  EXPECT_EQ(e.context().file, "/ws/test.vfw");
  EXPECT_EQ(e.context().line, 4);
  EXPECT_EQ(e.context().processor, "a");
  EXPECT_NE(std::string(e.what()).find("unknown processor type 'Nope'"), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("TestSource"), std::string::npos);  // lists known types
}

TEST_F(Workspace, UnknownPropertyNamesIt) {
  const Error e = loadError(
      "voxflow: 1\nprocessors:\n  a:\n    type: TestSource\n    properties:\n      valu: 3\n");
  EXPECT_EQ(e.context().line, 6);
  EXPECT_EQ(e.context().processor, "a");
  EXPECT_EQ(e.context().property, "valu");
  EXPECT_NE(std::string(e.what()).find("properties: value, label"), std::string::npos) << e.what();
}

TEST_F(Workspace, WrongTypeAndOutOfRangeValues) {
  Error e = loadError(
      "voxflow: 1\nprocessors:\n  a:\n    type: TestSource\n    properties:\n      value: [1]\n");
  EXPECT_EQ(e.context().line, 6);
  EXPECT_EQ(e.context().property, "value");
  EXPECT_NE(std::string(e.what()).find("expected an integer"), std::string::npos) << e.what();
  e = loadError(
      "voxflow: 1\nprocessors:\n  a:\n    type: TestSource\n    properties:\n      value: 300\n");
  EXPECT_EQ(e.context().line, 6);
  EXPECT_NE(std::string(e.what()).find("out of range [0, 255]"), std::string::npos) << e.what();
}

TEST_F(Workspace, BadConnectionsAndCycles) {
  const std::string procs =
      "voxflow: 1\nprocessors:\n  a:\n    type: TestFilter\n  b:\n    type: TestFilter\n"
      "  i:\n    type: TestImageSink\nconnections:\n";
  Error e = loadError(procs + "  - a.nope -> b.in\n");
  EXPECT_EQ(e.context().line, 10);
  EXPECT_NE(std::string(e.what()).find("no outport 'nope'"), std::string::npos) << e.what();
  e = loadError(procs + "  - a.out -> i.in\n");
  EXPECT_NE(std::string(e.what()).find("port types differ"), std::string::npos) << e.what();
  e = loadError(procs + "  - a.out -> b.in\n  - b.out -> a.in\n");
  EXPECT_EQ(e.context().line, 11);
  EXPECT_NE(std::string(e.what()).find("cycle"), std::string::npos) << e.what();
  e = loadError(procs + "  - a.out => b.in\n");
  EXPECT_NE(std::string(e.what()).find("processor.outport -> processor.inport"), std::string::npos);
}

TEST_F(Workspace, ALinkFollowerSetInTheFileIsAnError) {
  // The second side of a link takes the first side's value; a value written for it would be
  // silently lost.
  const std::string ws =
      "voxflow: 1\nprocessors:\n  a:\n    type: TestFilter\n    properties:\n      gain: 2\n"
      "  b:\n    type: TestFilter\nlinks:\n";
  const Error e = loadError(ws + "  - b.gain <-> a.gain\n");
  EXPECT_EQ(e.context().line, 10);
  EXPECT_NE(std::string(e.what()).find("'a.gain' is set in the workspace"), std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("swap the sides"), std::string::npos);
  // The set property on the first side is what links are for.
  auto net = parseWorkspace(ws + "  - a.gain <-> b.gain\n", "/ws/x.vfw");
  EXPECT_EQ(static_cast<FloatProperty&>(net->property("b.gain")).get(), 2.0);
}

TEST_F(Workspace, VersionAndSyntax) {
  EXPECT_NE(std::string(loadError("processors: {}\n").what()).find("missing 'voxflow: 1'"),
            std::string::npos);
  EXPECT_NE(std::string(loadError("voxflow: 2\n").what()).find("not supported"), std::string::npos);
  const Error e = loadError("voxflow: 1\nprocessors:\n  a: [\n");
  EXPECT_GT(e.context().line, 0);
  EXPECT_NE(std::string(e.what()).find("not valid YAML"), std::string::npos);
  EXPECT_NE(
      std::string(loadError("voxflow: 1\nprocesors: {}\n").what()).find("unknown key 'procesors'"),
      std::string::npos);
}

TEST_F(Workspace, PropertyAssignments) {
  auto net = parseWorkspace(kWorkspace, "/ws/test.vfw");
  applyPropertyAssignment(*net, "src.value=9");
  EXPECT_EQ(static_cast<MockSource&>(net->get("src")).value.get(), 9);
  EXPECT_THROW(applyPropertyAssignment(*net, "src.value"), Error);
  EXPECT_THROW(applyPropertyAssignment(*net, "src.value=abc"), Error);
  EXPECT_THROW(applyPropertyAssignment(*net, "nope.value=1"), Error);
}

TEST_F(Workspace, SavesAtomically) {
  TempDir dir;
  auto net = parseWorkspace(kWorkspace, "/ws/test.vfw");
  saveWorkspace(*net, dir / "saved.vfw");
  auto back = loadWorkspace(dir / "saved.vfw");
  EXPECT_EQ(back->processors().size(), 3u);
  EXPECT_TRUE(filesContaining(dir.path(), ".tmp").empty());
  EXPECT_THROW(saveWorkspace(*net, dir / "missing-folder" / "x.vfw"), Error);
}
