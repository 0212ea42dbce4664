#include "raycasting/reference_raycaster.hpp"

#include <cmath>
#include <cstdio>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/reference/converged_reference.hpp"
#include "voxflow/reference/reference_renderer.hpp"

namespace voxflow {

const ProcessorInfo& ReferenceRaycaster::processorInfo() {
  static const ProcessorInfo info{
      "ReferenceRaycaster",
      "Reference Raycaster",
      "raycasting",
      "The CPU reference renderer (docs/accuracy.md) in a workspace: the GL ray casters' ports "
      "and scene properties (not their GPU storage and lookup settings, which would change "
      "nothing here), the same scene (cameras and views from the entry points), rendered in double "
      "precision with the transfer function evaluated or "
      "integrated exactly (classification; pre-integrated by default). With tolerance > 0 it "
      "starts at samplingRate and doubles it until two successive images differ by at most the "
      "tolerance in every channel or maxSamplingRate is reached, and logs the rate and the "
      "error estimate it reached; pre-integrated, it then follows the trilinear field between "
      "samples (refinement; to 1e-6 of the value range when refinement is 1). What `voxflow bench "
      "--write-reference` writes, for regression "
      "renders and side-by-side comparisons. Minutes per frame on large images.",
      false,
      false};
  return info;
}

ReferenceRaycaster::ReferenceRaycaster()
    : tolerance("tolerance", "Tolerance", 0.25 / 255.0, 0.0, 1.0,
                "Largest channel change allowed between the last two images of the refinement; "
                "0: one image at samplingRate, no refinement."),
      maxSamplingRate("maxSamplingRate", "Max sampling rate", 128.0, 0.001, 4096.0,
                      "The refinement stops at this many samples per voxel.") {
  addProperty(tolerance);
  addProperty(maxSamplingRate);
  // The GL casters' storage and lookup settings: the reference reads the voxels and evaluates
  // the transfer function exactly in double on the CPU and always gives a float image, so none
  // of them would change its picture. Off its list, setting one is an error, not ignored.
  for (Property* p : std::initializer_list<Property*>{
           &outputFormat, &volumeSampling, &poolBrickSize, &poolStreaming, &volumePrecision,
           &gradients, &transferFunctionResolution}) {
    removeProperty(*p);
  }
  samplingRate.setDefault(8.0);
  samplingRate.resetToDefault();
  ertThreshold.setDefault(1.0);
  ertThreshold.resetToDefault();
  classification.setDefault("preintegrated");
  classification.resetToDefault();
}

void ReferenceRaycaster::process(EvaluationContext& ctx) {
  volume.require();
  auto entryImg = entry.require();
  auto exitImg = exit.require();
  if (entryImg->size() != exitImg->size()) throw Error("entry and exit images differ in size");
  const RenderDescription scene = renderDescription();
  std::shared_ptr<Image> out;
  if (tolerance.get() > 0.0) {
    if (!(maxSamplingRate.get() >= 2.0 * samplingRate.get())) {
      throw Error("maxSamplingRate must be at least twice samplingRate to estimate the error");
    }
    reference::ConvergenceOptions co;
    co.startRate = samplingRate.get();
    co.maxRate = maxSamplingRate.get();
    co.tolerance = tolerance.get();
    co.classification = scene.classification;
    // Refinement as the properties say; off, the converging reference still follows the
    // trilinear field (to 1e-6 of the value range), as `voxflow bench`'s does.
    if (scene.refinement.enabled()) co.refinement = scene.refinement;
    co.onRate = [&](double rate) {
      if (ctx.log) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "reference: %g samples per voxel", rate);
        ctx.log(buf);
      }
    };
    if (!(ertThreshold.get() >= 1.0)) {
      throw Error(
          "a converging reference needs ertThreshold 1 (early termination would be part "
          "of its error)");
    }
    const auto r = reference::renderConvergedReference(scene, co);
    result_ = {r.rate, r.errorEstimate, r.converged};
    out = r.image;
  } else {
    out = reference::renderReferenceImage(scene, reference::optionsMatching(scene));
    result_ = {samplingRate.get(), NAN, false};
  }
  if (ctx.log) {
    char buf[160];
    if (tolerance.get() > 0.0) {
      std::snprintf(buf, sizeof buf,
                    "reference: %g samples per voxel, error estimate %.3g/255 (%s %.3g/255)",
                    result_.rate, result_.errorEstimate * 255.0,
                    result_.converged ? "within" : "NOT within", tolerance.get() * 255.0);
    } else {
      std::snprintf(buf, sizeof buf, "reference: %g samples per voxel, no refinement",
                    result_.rate);
    }
    ctx.log(buf);
  }
  out->setViewLayout(entryImg->viewLayout());
  image.setData(std::move(out));
}

}  // namespace voxflow
