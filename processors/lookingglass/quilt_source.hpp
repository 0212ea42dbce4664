#pragma once
#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"

namespace voxflow {

// Reads any quilt image, so that it can be swizzled: the tiles come from the file name's
// `_qs{cols}x{rows}a{aspect}` part or from the properties.
class QuiltSource : public Processor {
 public:
  QuiltSource();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataOutport<Image> quilt{"quilt", "The quilt, with its tiles (no cameras)."};
  // Makes this source output `image` instead of reading 'file' (which must then be empty):
  // a quilt given in code (Python: voxflow.swizzle). 'tiles' must be set. Null forgets it.
  void provide(std::shared_ptr<const Image> image);
  FilePathProperty file;
  IntVec2Property tiles;

 private:
  std::shared_ptr<const Image> provided_;
};

}  // namespace voxflow
