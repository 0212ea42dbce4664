#pragma once
// What a ray caster renders, in renderer-independent terms, so the reference renderer (and
// benchmarks and regression renders) can render the same scene and measure the difference.
// Ray casters implement ReferenceComparable; modules never need to know processor classes.
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/camera.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow {

struct ShadingParameters {
  bool enabled = false;
  double ambient = 0.3;
  double diffuse = 0.7;
  double specular = 0.2;
  double shininess = 20.0;
};

// How a sample is classified (docs/accuracy.md): the transfer function at the sample's value
// (point sampling), or pre-integrated over the segment from the previous sample's value to
// this one's (TransferFunction::integrateSegment), which resolves narrow transfer-function
// features at any step.
enum class Classification { Pointwise, PreIntegrated };

// Pre-integrated stretches that follow the trilinear field instead of taking the value as linear
// between two samples (docs/accuracy.md, "Refinement"): each stretch is cut at the voxel-cell
// faces it crosses, and each piece (one cell's cubic) into 3m <= maxChords chords, as few as keep
// every chord within `tolerance` (normalised value) of the cubic. maxChords 1: off.
struct FieldRefinement {
  int maxChords = 1;
  double tolerance = 0.0;
  bool enabled() const { return maxChords > 1; }
};

struct RenderDescription {
  std::shared_ptr<const Volume> volume;
  TransferFunction transferFunction;
  Camera camera;  // the single view's (with `views`: view 0's)
  glm::ivec2 imageSize{1, 1};
  // Several views in one image (a quilt): each tile rendered with its own camera. Null: one
  // view of `camera` over the whole image.
  std::shared_ptr<const ViewLayout> views;
  double samplingRate = 2.0;          // the ray caster's (the reference uses its own)
  double ertThreshold = 0.99;         // the ray caster's
  glm::dvec4 background{0, 0, 0, 1};  // straight RGBA
  ShadingParameters shading;
  bool nearestSampling = false;  // the voxel the sample falls in, not trilinear (label volumes)
  Classification classification = Classification::Pointwise;  // the ray caster's
  FieldRefinement refinement;                                 // the ray caster's
};

class ReferenceComparable {
 public:
  virtual ~ReferenceComparable() = default;
  // Valid after the processor has run (it needs its input volume).
  virtual RenderDescription renderDescription() const = 0;
};

}  // namespace voxflow
