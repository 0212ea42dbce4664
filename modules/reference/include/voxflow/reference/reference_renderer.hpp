#pragma once
// The reference renderer: a CPU evaluation of the volume rendering integral of docs/conventions.md
// §5, independent of the GLSL code, in double precision, multithreaded with oneTBB. It is what
// every GL ray caster's error is measured against.
//
// Model: samples at t_k = k * dt from the ray origin (the global sample phase), trilinear
// interpolation on voxel centres, the transfer function evaluated exactly (no LUT) at each
// sample or, pre-integrated, integrated exactly over the values between the previous sample
// and this one, extinction sigma = -ln(1 - a) / ds0 applied exactly per step
// (alpha = 1 - exp(-sigma * dt), through expm1),
// front-to-back premultiplied compositing, optional Blinn-Phong headlight shading with
// central-difference gradients, and — unlike the GL ray casters by default — no early ray
// termination and much finer steps.
#include <functional>
#include <vector>

#include "voxflow/core/image.hpp"
#include "voxflow/core/render_description.hpp"

namespace voxflow::reference {

struct ReferenceOptions {
  double samplingRate = 16.0;  // samples per voxel length (GL ray casters default to 2)
  double ertThreshold = 1.0;   // 1: no early termination
  // Pre-integrated by default: it converges at second order in the step for any transfer
  // function, point sampling only at first order where the transfer function is narrow.
  Classification classification = Classification::PreIntegrated;
  // Pre-integrated only: follow the trilinear field between samples (FieldRefinement).
  FieldRefinement refinement;
  // Called with the fraction done (0..1) from time to time, from worker threads (so it must be
  // thread-safe); may be empty.
  std::function<void(double)> progress;
};

// Options that reproduce a ray caster's own sampling rate and early termination, so that a
// comparison isolates precision from quadrature error.
inline ReferenceOptions optionsMatching(const RenderDescription& scene) {
  ReferenceOptions opt;
  opt.samplingRate = scene.samplingRate;
  opt.ertThreshold = scene.ertThreshold;
  opt.classification = scene.classification;
  opt.refinement = scene.refinement;
  return opt;
}

// Premultiplied linear RGBA in double, rows bottom-up (like voxflow::Image), 4 per pixel.
std::vector<double> renderReference(const RenderDescription& scene, const ReferenceOptions& opt);

// The same as an RGBA32F Image.
std::shared_ptr<Image> renderReferenceImage(const RenderDescription& scene,
                                            const ReferenceOptions& opt);

// Trilinear interpolation of `volume` at texture coordinate p (voxel centres at (i+0.5)/dim,
// clamped at the borders), in data units. Non-finite voxels are transparent: NaN when they
// carry more than kInvalidWeightLimit of the weight, else the valid voxels renormalised.
double sampleTrilinear(const Volume& volume, const glm::dvec3& p);
inline constexpr double kInvalidWeightLimit = 1.0 / 512.0;
// The voxel whose cell holds texture coordinate p (clamped to the volume), in data units; NaN
// voxels stay NaN (transparent). RenderDescription::nearestSampling selects it.
double sampleNearest(const Volume& volume, const glm::dvec3& p);

}  // namespace voxflow::reference
