#pragma once
// Volume readers through VTK (docs/vtk.md): legacy .vtk (STRUCTURED_POINTS), MetaImage
// (.mha, .mhd with its detached data) and VTK XML image data (.vti). DICOM is the dicom
// module's (GDCM).
// VTK's messages become voxflow::Error naming the file.
#include <filesystem>
#include <memory>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::vtk {

std::shared_ptr<Volume> readLegacyVtkVolume(const std::filesystem::path& file);
std::shared_ptr<Volume> readMetaImageVolume(const std::filesystem::path& file,
                                            const io::ReadOptions& options = {});
// VTK XML image data (.vti) through vtkXMLImageDataReader: every encoding, compressor, type
// and byte order; the point scalars (else the first point array), else cell data as point
// data at the cell centres; one component. Sizes the file states are checked against the file
// and the memory budget first.
std::shared_ptr<Volume> readVtiVolume(const std::filesystem::path& file,
                                      const io::ReadOptions& options = {});

// Adds the readers above to voxflow::io::readVolume.
void registerReaders();

}  // namespace voxflow::vtk
