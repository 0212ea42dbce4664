#pragma once
// The one table of volume formats voxflow reads (issue 16): readVolume dispatches on it,
// VolumeSource offers its extensions, VolumeSequenceSource takes a folder's frames by it, and
// error messages, `describe` and the docs list it. A format added here is readable
// everywhere at once.
#include <filesystem>
#include <string>
#include <vector>

namespace voxflow::io {

struct VolumeFormat {
  std::string name;                     // "NIfTI-1/2"
  std::vector<std::string> extensions;  // lower case, with the dot: ".nii", ".nii.gz"
  std::string module;                   // "" (always built), "vtk" or "vdb" (optional modules)
  bool frames = false;                  // one file may hold several frames (4D NIfTI)
  bool sparse = false;                  // brings its own brick statistics (sparse grids)
  bool folder = false;                  // also read as a folder (TIFF slices, a DICOM series)
  // Extensions (among `extensions`) of the data half of a header/data pair (a NIfTI-1 .img):
  // a name of the volume, but not a frame of its own in a folder of frames.
  std::vector<std::string> dataHalves = {};
};

const std::vector<VolumeFormat>& volumeFormats();
// The format of `file` by its extension (the longest that matches, ignoring case), or null.
const VolumeFormat* volumeFormatOf(const std::filesystem::path& file);
// Whether `file` is the data half of a pair (the .img of a .hdr/.img NIfTI).
bool isDataHalf(const std::filesystem::path& file);
// Every extension of every format, in table order.
std::vector<std::string> volumeFileExtensions();
// "Inviwo .dat + raw (.dat), NRRD (.nrrd, .nhdr), ...; with the vtk module: ..." for messages
// and documentation.
std::string volumeFormatsText();

}  // namespace voxflow::io
