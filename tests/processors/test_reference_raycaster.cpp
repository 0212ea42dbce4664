// ReferenceRaycaster: the reference renderer in a network, with and without refinement.
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/reference_raycaster.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/converged_reference.hpp"
#include "voxflow/reference/image_metrics.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
struct Rig : SingleCasterRig<ReferenceRaycaster> {
  explicit Rig(std::shared_ptr<Volume> v) : SingleCasterRig(std::move(v)) {
    Camera c;
    c.lookFrom = {0.9, 0.6, 1.4};
    eep->camera.set(c);
    eep->imageSize.set({20, 16});
  }
};
}  // namespace

class ReferenceRaycasterTest : public BackendTest {};

TEST_P(ReferenceRaycasterTest, RendersWhatTheReferenceRendererRendersForItsScene) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {24, 24, 24}, VoxelFormat::U8, 3);
  Rig rig(vol);
  rig.rc->shading.set(true);
  rig.rc->tolerance.set(0.0);
  rig.rc->samplingRate.set(4.0);
  Evaluator(rig.net).evaluate(*ctx_);
  const RenderDescription d = rig.rc->renderDescription();
  EXPECT_EQ(d.classification, Classification::PreIntegrated);  // its default
  const auto direct = reference::renderReferenceImage(d, reference::optionsMatching(d));
  EXPECT_EQ(reference::compareImages(*rig.keep->image, *direct).maxAbs, 0.0);
  EXPECT_EQ(rig.rc->result().rate, 4.0);

  // Refined: the converged image, with what it reached.
  rig.rc->tolerance.set(0.5 / 255.0);
  rig.rc->maxSamplingRate.set(64.0);
  Evaluator(rig.net).evaluate(*ctx_);
  reference::ConvergenceOptions co;
  co.startRate = 4.0;
  co.maxRate = 64.0;
  co.tolerance = 0.5 / 255.0;
  const auto converged = reference::renderConvergedReference(d, co);
  EXPECT_EQ(reference::compareImages(*rig.keep->image, *converged.image).maxAbs, 0.0);
  EXPECT_EQ(rig.rc->result().rate, converged.rate);
  EXPECT_EQ(rig.rc->result().converged, converged.converged);
  EXPECT_LE(rig.rc->result().errorEstimate, 0.5 / 255.0);
  EXPECT_GT(rig.rc->result().rate, 4.0);

  // Early termination would be part of the error it estimates.
  rig.rc->ertThreshold.set(0.99);
  EXPECT_THROW(Evaluator(rig.net).evaluate(*ctx_), Error);
}

VOXFLOW_INSTANTIATE_BACKENDS(ReferenceRaycasterTest);

TEST(ReferenceRaycasterProperties, TheGlCastersStorageSettingsAreNotItsOwn) {
  // The reference reads voxels and evaluates the transfer function exactly on the CPU, into a
  // float image: how a GL caster stores the volume, filters it, looks the transfer function up
  // or stores its picture would change nothing. So they are not its properties, and a workspace
  // that sets one is told so instead of being ignored.
  ReferenceRaycaster rc;
  for (const char* gpuOnly : {"outputFormat", "volumeSampling", "poolBrickSize", "poolStreaming",
                              "volumePrecision", "gradients", "transferFunctionResolution"}) {
    EXPECT_EQ(rc.property(gpuOnly), nullptr) << gpuOnly;
  }
  for (const char* scene :
       {"transferFunction", "samplingRate", "ertThreshold", "shading", "background", "camera",
        "volumeFilter", "classification", "refinement", "tolerance", "maxSamplingRate"}) {
    EXPECT_NE(rc.property(scene), nullptr) << scene;
  }
  try {
    parseWorkspace(
        "voxflow: 1\nprocessors:\n  reference:\n    type: ReferenceRaycaster\n    properties:\n"
        "      volumeSampling: pool\n",
        "reference.vfw");
    FAIL() << "a GL storage setting on the reference was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown property"), std::string::npos) << what;
    EXPECT_NE(what.find("volumeSampling"), std::string::npos) << what;
  }
}
