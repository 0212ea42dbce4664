#pragma once
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {

// The reference renderer as a processor (modules/reference, docs/accuracy.md): on the CPU, in
// double precision, the scene a GL ray caster with the same ports and properties renders, any
// number of views. With a tolerance it refines its own rate until two successive images differ
// by at most that much, and says what it reached.
class ReferenceRaycaster : public RaycasterBase {
 public:
  ReferenceRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  FloatProperty tolerance;
  FloatProperty maxSamplingRate;

  // Of the last process(): the rate of the image and its error estimate (NaN without
  // refinement), and whether it converged.
  struct Result {
    double rate = 0.0;
    double errorEstimate = 0.0;
    bool converged = false;
  };
  const Result& result() const { return result_; }

 private:
  Result result_;
};

}  // namespace voxflow
