#include "register_processors.hpp"

#include "output/image_export.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/registry.hpp"

namespace voxflow {

void registerBuiltinProcessors() {
  auto& r = ProcessorRegistry::instance();
  r.add<VolumeSource>();
  r.add<EntryExitPoints>();
  r.add<VolumeRaycaster>();
  r.add<ImageExport>();
}

}  // namespace voxflow
