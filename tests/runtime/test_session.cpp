// voxflow::Session, the C++ API of docs/cpp-api.md: load, set, image, run; what it evaluates and
// what it re-runs after a change; its errors.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/registry.hpp"
#include "voxflow/runtime/session.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {
SessionOptions backend(const std::string& name) {
  SessionOptions o;
  o.backend = name;
  return o;
}
SessionOptions osmesa() {
  return backend("osmesa");
}
}  // namespace

TEST(Session, LoadsSetsAndEvaluatesOnlyWhatAnOutportNeeds) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png", 40));
  Session session(osmesa());
  auto net = session.load(dir / "w.vfw");
  const auto image = session.image(*net, "raycaster.image");
  ASSERT_TRUE(image);
  EXPECT_EQ(image->size(), glm::ivec2(40, 40));
  EXPECT_FALSE(fs::exists(dir / "out.png"));  // image() runs no export
  const EvaluationRecord first = session.run(*net);
  EXPECT_TRUE(fs::exists(dir / "out.png"));
  EXPECT_TRUE(first.ran("export"));
  EXPECT_FALSE(first.ran("source"));  // its result was kept from image()
  // A change re-runs what it invalidates, and the picture changes with it.
  Session::set(*net, "raycaster.samplingRate=4");
  const EvaluationRecord second = session.run(*net);
  EXPECT_TRUE(second.ran("raycaster"));
  EXPECT_FALSE(second.ran("source"));
  EXPECT_NE(session.glDescription(), "");
}

TEST(Session, BuildsANetworkInCodeAsTheGuideShows) {
  Session session(osmesa());
  Network net;
  auto& registry = ProcessorRegistry::instance();
  net.add("source", registry.create("VolumeSource"));
  net.add("eep", registry.create("EntryExitPoints"));
  net.add("raycaster", registry.create("VolumeRaycaster"));
  net.connect("source.volume", "eep.volume");
  net.connect("source.volume", "raycaster.volume");
  net.connect("eep.entry", "raycaster.entry");
  net.connect("eep.exit", "raycaster.exit");
  net.link("eep.camera", "raycaster.camera");
  Session::set(net, "source.dimensions=[16, 16, 16]");
  Session::set(net, "eep.imageSize=[24, 20]");
  const auto image = session.image(net, "raycaster.image");
  EXPECT_EQ(image->size(), glm::ivec2(24, 20));
}

TEST(Session, ErrorsNameWhatIsWrong) {
  EXPECT_NE(errorMessage([] { Session(backend("vulkan")); }).find("vulkan"), std::string::npos);
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png", 16));
  Session session(osmesa());
  auto net = session.load(dir / "w.vfw");
  EXPECT_NE(errorMessage([&] { session.image(*net, "raycaster.nope"); }).find("raycaster.nope"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { session.image(*net, "source.volume"); }).find("not an image"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { Session::set(*net, "raycaster.samplingRate=fast"); }), "");
  EXPECT_NE(errorMessage([&] { session.load(dir / "missing.vfw"); }).find("missing.vfw"),
            std::string::npos);
}
