#pragma once
// Volume readers through VTK (docs/vtk.md): legacy .vtk (STRUCTURED_POINTS), MetaImage
// (.mha, .mhd with its detached data) and DICOM (one .dcm file or a folder holding one series).
// VTK's messages become voxflow::Error naming the file.
#include <filesystem>
#include <memory>

#include "voxflow/core/volume.hpp"

namespace voxflow::vtk {

std::shared_ptr<Volume> readLegacyVtkVolume(const std::filesystem::path& file);
std::shared_ptr<Volume> readMetaImageVolume(const std::filesystem::path& file);
// A DICOM series: `path` is a folder (all its slices, ordered by VTK's reader along the slice
// normal) or one file. Rows run down the image in DICOM; the model matrix keeps the patient's
// orientation (ImageOrientationPatient) and position (ImagePositionPatient).
std::shared_ptr<Volume> readDicomVolume(const std::filesystem::path& path);

// Adds the readers above to voxflow::io::readVolume.
void registerReaders();

}  // namespace voxflow::vtk
