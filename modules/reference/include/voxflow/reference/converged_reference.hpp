#pragma once
// A reference image whose own error is known: the reference renderer at rate r and 2r, doubled
// until the two differ by at most a tolerance (or a cap is reached), and the key under which
// such an image may be cached (docs/accuracy.md).
#include <functional>
#include <memory>
#include <string>

#include "voxflow/core/image.hpp"
#include "voxflow/core/render_description.hpp"

namespace voxflow::reference {

struct ConvergenceOptions {
  double startRate = 8.0;           // samples per voxel of the first image
  double tolerance = 0.25 / 255.0;  // largest channel change allowed between the last two
  double maxRate = 128.0;           // no image finer than this
  Classification classification = Classification::PreIntegrated;
  // Pre-integrated, the reference follows the trilinear field to 1e-6 of the value range
  // between samples, so that at moderate rates only shading's error remains to converge.
  FieldRefinement refinement{96, 1.0e-6};
  // Called before each image with its rate; may be empty.
  std::function<void(double rate)> onRate;
};

struct ConvergedReference {
  std::shared_ptr<Image> image;  // the finest image rendered
  double rate = 0.0;             // its samples per voxel
  // Largest channel difference between it and the image at half its rate: the error of the
  // coarser image, so an upper estimate of this one's for any scheme converging at first order
  // or faster (the reference's pre-integration converges at second order).
  double errorEstimate = 0.0;
  bool converged = false;  // errorEstimate <= tolerance
};

// Throws voxflow::Error for rates that are not positive or a cap below the start rate.
ConvergedReference renderConvergedReference(const RenderDescription& scene,
                                            const ConvergenceOptions& opt);

// Everything the reference image of `scene` depends on, exactly (hexadecimal floats): the
// volume's identity (Volume::identity, never its address, which a later volume can reuse), its
// placement and value range, the transfer function, every view's camera, image size,
// background, shading, the volume filter, and `options` (the reference's own settings). Not
// the ray caster's sampling rate, early termination or classification.
std::string referenceKey(const RenderDescription& scene, const std::string& options);
std::string referenceKey(const RenderDescription& scene, const ConvergenceOptions& options);

}  // namespace voxflow::reference
