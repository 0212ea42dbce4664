// One table of volume formats (issue 16, voxflow/io/volume_formats.hpp): what readVolume
// reads, what VolumeSource offers, what a sequence folder takes and what messages list are the
// same set. A folder of .vti frames was once rejected while the same frames as a %d pattern
// rendered, because the lists had drifted apart.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "sources/volume_source.hpp"
#include "test_util.hpp"
#include "voxflow/io/volume_formats.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {

std::string vti(int k) {
  std::string values;
  for (int i = 0; i < 8; ++i) values += std::to_string((i * 30 + k) % 256) + " ";
  return "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><PointData "
         "Scalars=\"s\"><DataArray Name=\"s\" type=\"UInt8\" format=\"ascii\">" +
         values + "</DataArray></PointData></ImageData></VTKFile>";
}

}  // namespace

TEST(VolumeFormats, EveryListIsTheTable) {
  const std::vector<std::string> table = io::volumeFileExtensions();
  // VolumeSource's file property: the table and a folder.
  VolumeSource source;
  std::vector<std::string> offered = source.file.extensions();
  offered.erase(std::remove(offered.begin(), offered.end(), "/"), offered.end());
  EXPECT_EQ(std::set<std::string>(offered.begin(), offered.end()),
            std::set<std::string>(table.begin(), table.end()));
  // readVolume's message for an unknown extension names every one.
  TempDir dir;
  writeFile(dir / "v.xyz", "x");
  const std::string m = errorMessage([&] { io::readVolume(dir / "v.xyz"); });
  for (const std::string& e : table) EXPECT_NE(m.find(e), std::string::npos) << e << "\n" << m;
  // Each extension finds its format, whatever its case; .nii.gz is not taken for .gz.
  for (const io::VolumeFormat& f : io::volumeFormats()) {
    for (const std::string& e : f.extensions) {
      std::string upper = e;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      ASSERT_NE(io::volumeFormatOf("a" + upper), nullptr) << e;
      EXPECT_EQ(io::volumeFormatOf("a" + upper)->name, f.name) << e;
    }
  }
  EXPECT_EQ(io::volumeFormatOf("a.raw"), nullptr);
}

TEST(VolumeFormats, AFolderOfFramesTakesEveryFormatAPatternTakes) {
  TempDir dir;
  fs::create_directories(dir / "frames");
  for (int k = 0; k < 3; ++k)
    writeFile(dir / "frames" / ("t_" + std::to_string(k) + ".vti"), vti(k));
  const auto byFolder = io::sequenceFramePaths(dir / "frames");
  const auto byPattern = io::sequenceFramePaths(dir / "frames" / "t_%d.vti");
  EXPECT_EQ(byFolder, byPattern);
  ASSERT_EQ(byFolder.size(), 3u);
  // (Reading .vti frames needs the vtk module: tests/vtk/test_vti_reader.cpp.)
}
