// The evaluator's record on a real rendering network (docs/conventions.md §4).
#include "processors/processor_test_util.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/core/error.hpp"

using namespace voxflow;
using namespace voxflow::test;

TEST(Evaluation, TransferFunctionChangeRerunsOnlyTheRayCasterAndWhatItFeeds) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png"));
  auto net = loadWorkspace(dir / "w.vfw");
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  Evaluator ev(*net);
  EXPECT_EQ(ev.evaluate(*ctx).ranIdentifiers(),
            (std::vector<std::string>{"source", "eep", "raycaster", "export"}));
  auto& rc = static_cast<VolumeRaycaster&>(net->get("raycaster"));
  rc.transferFunction.set(TransferFunction({{0.0, {1, 0, 0, 0}}, {1.0, {1, 0, 0, 0.5}}}));
  const auto rec = ev.evaluate(*ctx);
  EXPECT_EQ(rec.ranIdentifiers(), (std::vector<std::string>{"raycaster", "export"}));
  EXPECT_FALSE(rec.ran("source"));
  EXPECT_FALSE(rec.ran("eep"));
  // A camera change (linked) re-runs entry/exit points too, but never the source.
  applyPropertyAssignment(*net, "eep.camera={lookFrom: [0, 0, 2.5]}");
  EXPECT_EQ(ev.evaluate(*ctx).ranIdentifiers(),
            (std::vector<std::string>{"eep", "raycaster", "export"}));
}

TEST(Evaluation, AnExportNotFedByTheRayCasterDoesNotRunIt) {
  TempDir dir;
  std::string ws = smallWorkspace("out.png");
  ws.replace(ws.find("  - raycaster.image -> export.image\n"),
             std::string("  - raycaster.image -> export.image\n").size(),
             "  - eep.entry -> export.image\n");
  writeFile(dir / "w.vfw", ws);
  auto net = loadWorkspace(dir / "w.vfw");
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  const auto rec = Evaluator(*net).evaluate(*ctx);
  EXPECT_EQ(rec.ranIdentifiers(), (std::vector<std::string>{"source", "eep", "export"}));
  EXPECT_EQ(rec.find("raycaster"), nullptr);
  EXPECT_TRUE(std::filesystem::exists(dir / "out.png"));
}

TEST(Evaluation, GpuProcessorsAreTimed) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png"));
  auto net = loadWorkspace(dir / "w.vfw");
  // EGL: its timestamps are meaningful on llvmpipe and on GPUs (OSMesa's are not).
  auto ctx = glEvaluationContext(gl::Backend::Egl);
  Evaluator ev(*net);
  ev.setGpuTimerFactory([&](const Processor& p) -> std::unique_ptr<GpuTimer> {
    if (!p.info().usesGpu) return nullptr;
    ctx->get<gl::Context>().makeCurrent();
    return std::make_unique<gl::TimerQuery>();
  });
  const auto rec = ev.evaluate(*ctx);
  EXPECT_GE(rec.find("raycaster")->gpuMs, 0.0);
  EXPECT_LT(rec.find("source")->gpuMs, 0.0);  // CPU-only: not measured
  EXPECT_GT(rec.find("raycaster")->wallMs, 0.0);
}
