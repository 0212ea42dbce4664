#include "register_processors.hpp"

#include "bvh/bvh_raycaster.hpp"
#include "ess/ess_info_generator.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "lookingglass/looking_glass_swizzler.hpp"
#include "lookingglass/quilt_source.hpp"
#include "octree/octree_raycaster.hpp"
#include "output/image_export.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "raycasting/reference_raycaster.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "sources/volume_sequence_source.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/registry.hpp"

namespace voxflow {

void registerBuiltinProcessors() {
  auto& r = ProcessorRegistry::instance();
  r.add<VolumeSource>();
  r.add<VolumeSequenceSource>();
  r.add<EntryExitPoints>();
  r.add<MultiViewEntryExitPoints>();
  r.add<VolumeRaycaster>();
  r.add<ReferenceRaycaster>();
  r.add<ImageExport>();
  r.add<ESSInfoGenerator>();
  r.add<OctreeRaycaster>();
  r.add<BrickLightFieldRaycaster>();
  r.add<BvhRaycaster>();
  r.add<QuiltSource>();
  r.add<LookingGlassSwizzler>();
}

}  // namespace voxflow
