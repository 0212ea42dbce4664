#pragma once
// Volume readers through VTK (docs/vtk.md): legacy .vtk (STRUCTURED_POINTS), MetaImage
// (.mha, .mhd with its detached data), VTK XML image data (.vti) and DICOM (one .dcm file or a
// folder holding one series).
// VTK's messages become voxflow::Error naming the file.
#include <filesystem>
#include <memory>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::vtk {

std::shared_ptr<Volume> readLegacyVtkVolume(const std::filesystem::path& file);
std::shared_ptr<Volume> readMetaImageVolume(const std::filesystem::path& file,
                                            const io::ReadOptions& options = {});
// A DICOM series: `path` is a folder holding one series (every .dcm file, or file with the DICM
// preamble) or a single file. Each file is read by VTK on its own; the slices are ordered along
// their normal (ImagePositionPatient projected on the cross product of ImageOrientationPatient's
// directions) and must be evenly spaced, one size, one orientation. The model matrix puts the
// volume in patient space (mm): x along the rows, y down the columns, z along the normal.
std::shared_ptr<Volume> readDicomVolume(const std::filesystem::path& path);
// VTK XML image data (.vti) through vtkXMLImageDataReader: every encoding, compressor, type
// and byte order; the point scalars (else the first point array), else cell data as point
// data at the cell centres; one component. Sizes the file states are checked against the file
// and the memory budget first.
std::shared_ptr<Volume> readVtiVolume(const std::filesystem::path& file,
                                      const io::ReadOptions& options = {});

// Adds the readers above to voxflow::io::readVolume.
void registerReaders();

}  // namespace voxflow::vtk
