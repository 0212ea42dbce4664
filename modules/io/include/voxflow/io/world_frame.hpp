#pragma once
// The one conversion of a file's geometry into voxflow's world frame (docs/conventions.md §8):
// RAS for anatomical data, the file's own coordinates for formats that declare no anatomy.
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::io {

// Mirrors `volume`'s model matrix from the frame its reader recorded
// (`volume.source().frame`) into RAS and records that it did; a volume already in RAS or
// without an anatomical frame is left as it is. Idempotent.
void toVoxflowWorld(Volume& volume);

// Places `volume` by the map from voxel indices to world positions of voxel centres (NIfTI's
// and nibabel's affine, VTK's origin + direction x spacing): spacing from the axes' lengths, the
// model's columns their directions, its translation the box corner. Throws voxflow::Error (in
// `context`) for a zero or non-finite axis.
void placeVoxelCentres(Volume& volume, const glm::dmat4& indexToWorld,
                       const ErrorContext& context = {});

// The anatomical frame a NRRD `space:` value names ("left-posterior-superior", "LPS",
// "right-anterior-superior-time", ...; case ignored); None for the non-anatomical spaces
// ("3D-right-handed", "scanner-xyz", ...). Throws voxflow::Error for a value NRRD does not define.
AnatomicalFrame nrrdSpaceFrame(const std::string& space);

}  // namespace voxflow::io
