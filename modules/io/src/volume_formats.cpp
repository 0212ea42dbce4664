#include "voxflow/io/volume_formats.hpp"

#include "reader_util.hpp"

namespace voxflow::io {

const std::vector<VolumeFormat>& volumeFormats() {
  static const std::vector<VolumeFormat> formats = {
      {"Inviwo .dat + raw", {".dat"}, "", false, false, false},
      {"NRRD", {".nrrd", ".nhdr"}, "", false, false, false},
      {"NIfTI-1/2",
       {".nii", ".nii.gz", ".hdr", ".hdr.gz", ".img", ".img.gz"},
       "",
       true,
       false,
       false,
       {".img", ".img.gz"}},
      {"CCP4/MRC", {".ccp4", ".map", ".mrc"}, "", false, false, false},
      {"TIFF stack", {".tif", ".tiff"}, "", false, false, true},
      {"NanoVDB", {".nvdb"}, "", false, true, false},
      {"legacy VTK", {".vtk"}, "vtk", false, false, false},
      {"VTK XML image data", {".vti"}, "vtk", false, false, false},
      {"MetaImage", {".mha", ".mhd"}, "vtk", false, false, false},
      {"DICOM", {".dcm", ".ima"}, "dicom", false, false, true},
      {"OpenVDB", {".vdb"}, "vdb", false, true, false},
  };
  return formats;
}

const VolumeFormat* volumeFormatOf(const std::filesystem::path& file) {
  const VolumeFormat* best = nullptr;
  std::size_t longest = 0;
  for (const VolumeFormat& f : volumeFormats()) {
    for (const std::string& e : f.extensions) {
      if (e.size() > longest && detail::hasSuffix(file, e)) {
        best = &f;
        longest = e.size();
      }
    }
  }
  return best;
}

bool isDataHalf(const std::filesystem::path& file) {
  const VolumeFormat* f = volumeFormatOf(file);
  if (!f) return false;
  for (const std::string& e : f->dataHalves) {
    if (detail::hasSuffix(file, e)) return true;
  }
  return false;
}

std::vector<std::string> volumeFileExtensions() {
  std::vector<std::string> all;
  for (const VolumeFormat& f : volumeFormats())
    all.insert(all.end(), f.extensions.begin(), f.extensions.end());
  return all;
}

std::string volumeFormatsText() {
  auto list = [](const std::string& module) {
    std::string s;
    for (const VolumeFormat& f : volumeFormats()) {
      if (f.module != module) continue;
      std::string ext;
      for (const std::string& e : f.extensions) ext += (ext.empty() ? "" : ", ") + e;
      // DICOM files often have no extension: the preamble names them.
      const std::string more = f.name == "DICOM" ? "; any file with the DICM preamble" : "";
      s += (s.empty() ? "" : "; ") + f.name + " (" + ext + (f.folder ? ", or a folder" : "") +
           more + ")";
    }
    return s;
  };
  return list("") + "; with the vtk module: " + list("vtk") +
         "; with the dicom module: " + list("dicom") + "; with the vdb module: " + list("vdb");
}

}  // namespace voxflow::io
