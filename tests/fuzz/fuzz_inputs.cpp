#include "fuzz_inputs.hpp"

#if __has_include(<nanovdb/NanoVDB.h>)
#include <nanovdb/util/GridBuilder.h>
#include <nanovdb/util/IO.h>
#endif

#include <unistd.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <stdexcept>

#include "../dicom_test_writer.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/io/gzip.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/lookingglass/calibration.hpp"

namespace voxflow::fuzz {

namespace fs = std::filesystem;
using namespace voxflow::lookingglass;

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"workspace", "", ""},     {"calibration", "", ""},      {"nifti", ".nii", ""},
      {"nrrd", ".nrrd", ""},     {"mrc", ".mrc", ""},          {"vti", ".vti", "vtk"},
      {"dat", ".dat", ""},       {"tiff", ".tif", ""},         {"nanovdb", ".nvdb", ""},
      {"image", "", ""},         {"metaimage", ".mha", "vtk"}, {"dicom", ".dcm", "dicom"},
      {"openvdb", ".vdb", "vdb"}};
  return t;
}

const Target& target(const std::string& name) {
  for (const Target& t : targets()) {
    if (t.name == name) return t;
  }
  throw std::invalid_argument("no fuzz target '" + name + "'");
}

namespace {

// A scratch folder of this process (/dev/shm when there is one: no disk writes per input).
const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("voxflow-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

fs::path writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const fs::path p = scratch() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

}  // namespace

Outcome runOne(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const Target& t = target(name);
  try {
    if (t.name == "workspace") {
      parseWorkspace(std::string(reinterpret_cast<const char*>(data), size), scratch() / "in.vfw");
    } else if (t.name == "calibration") {
      parseCalibration(std::string(reinterpret_cast<const char*>(data), size), "visual.json")
          .validate();
    } else if (t.name == "image") {
      // The first byte picks the format the file is named as (compare and QuiltSource read
      // what OpenImageIO reads); the rest is the file.
      static const char* kExt[] = {".png", ".exr", ".tif", ".hdr"};
      const std::string ext = size > 0 ? kExt[data[0] % 4] : ".png";
      const fs::path p =
          writeScratch("in" + ext, size > 0 ? data + 1 : data, size > 0 ? size - 1 : 0);
      io::readImage(p);
    } else {
      const fs::path p = writeScratch("in" + t.extension, data, size);
      // Read in parts too, as a rank of a distributed run reads (docs/distributed.md), then all
      // of it: the region readers (plain layouts, NanoVDB's leaves, OpenVDB's delayed loading)
      // meet the same files. Whether the file is accepted is the whole read's answer.
      if (t.module.empty() || t.name == "openvdb") {
        try {
          io::ReadOptions inParts;
          inParts.onDemand = true;
          io::readVolume(p, inParts)->data();
        } catch (const Error&) {
        }
      }
      io::readVolume(p);
    }
  } catch (const Error&) {
    return Outcome::Rejected;
  }
  return Outcome::Accepted;
}

namespace {

template <class T>
void put(std::vector<std::uint8_t>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}

void save(const fs::path& file, const std::vector<std::uint8_t>& b) {
  std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

void save(const fs::path& file, const std::string& s) {
  std::ofstream(file, std::ios::binary) << s;
}

std::string gzipped(const std::vector<std::uint8_t>& in) {
  return io::gzipBytes(in.data(), in.size());
}

std::string base64(const std::vector<std::uint8_t>& in) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t{in[i]} << 16) |
                            (i + 1 < in.size() ? std::uint32_t{in[i + 1]} << 8 : 0) |
                            (i + 2 < in.size() ? in[i + 2] : 0);
    s += a[(n >> 18) & 63];
    s += a[(n >> 12) & 63];
    s += i + 1 < in.size() ? a[(n >> 6) & 63] : '=';
    s += i + 2 < in.size() ? a[n & 63] : '=';
  }
  return s;
}

std::vector<std::uint8_t> niftiSeed(int version, int type, int bytesPerVoxel) {
  const std::size_t header = version == 1 ? 352 : 544, voxels = 4 * 3 * 2;
  std::vector<std::uint8_t> b(header + voxels * static_cast<std::size_t>(bytesPerVoxel));
  if (version == 1) {
    put<std::int32_t>(b, 0, 348);
    const std::int16_t dims[] = {3, 4, 3, 2, 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(b, 40 + 2 * static_cast<std::size_t>(i), dims[i]);
    put<std::int16_t>(b, 70, static_cast<std::int16_t>(type));
    for (int i = 0; i < 4; ++i) put(b, 76 + 4 * static_cast<std::size_t>(i), 1.0f);
    put(b, 108, 352.0f);
    put<std::int16_t>(b, 254, 1);
    put(b, 280, 2.0f), put(b, 300, 3.0f), put(b, 320, 4.0f);
    std::memcpy(b.data() + 344, "n+1\0", 4);
  } else {
    put<std::int32_t>(b, 0, 540);
    std::memcpy(b.data() + 4, "n+2\0\r\n\032\n", 8);
    put<std::int16_t>(b, 12, static_cast<std::int16_t>(type));
    const std::int64_t dims[] = {3, 4, 3, 2, 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(b, 16 + 8 * static_cast<std::size_t>(i), dims[i]);
    for (int i = 0; i < 4; ++i) put(b, 104 + 8 * static_cast<std::size_t>(i), 1.0);
    put<std::int64_t>(b, 168, 544);
    put<std::int32_t>(b, 344, 1);  // qform
  }
  for (std::size_t i = header; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 37);
  if (type == 16) {
    for (std::size_t i = 0; i < voxels; ++i) put(b, header + 4 * i, 0.25f * static_cast<float>(i));
  }
  return b;
}

std::vector<std::uint8_t> mrcSeed(int mode, std::size_t width, std::int32_t extended) {
  const std::size_t count = 3 * 2 * 2;
  std::vector<std::uint8_t> b(1024 + static_cast<std::size_t>(extended) + count * width);
  put<std::int32_t>(b, 0, 3), put<std::int32_t>(b, 4, 2), put<std::int32_t>(b, 8, 2);
  put<std::int32_t>(b, 12, mode);
  put<std::int32_t>(b, 28, 3), put<std::int32_t>(b, 32, 2), put<std::int32_t>(b, 36, 2);
  put(b, 40, 3.0f), put(b, 44, 2.0f), put(b, 48, 2.0f);
  put(b, 52, 90.0f), put(b, 56, 90.0f), put(b, 60, 90.0f);
  put<std::int32_t>(b, 64, 3), put<std::int32_t>(b, 68, 1), put<std::int32_t>(b, 72, 2);
  put<std::int32_t>(b, 92, extended);
  std::memcpy(b.data() + 208, "MAP ", 4);
  b[212] = 0x44, b[213] = 0x41;
  for (std::size_t i = 1024 + static_cast<std::size_t>(extended); i < b.size(); ++i)
    b[i] = static_cast<std::uint8_t>(i * 11);
  if (mode == 2) {
    for (std::size_t i = 0; i < count; ++i)
      put(b, 1024 + static_cast<std::size_t>(extended) + 4 * i, static_cast<float>(i) - 3.0f);
  }
  return b;
}

std::string enhancedDicomSeed() {
  const std::string sop = "1.2.840.10008.5.1.4.1.1.4.1";
  test::DicomWriter d, orientation, shared;
  d.element(0x0008, 0x0016, "UI", sop);
  d.element(0x0008, 0x0018, "UI", "1.2.3.9");
  d.element(0x0020, 0x000E, "UI", "1.2.3.8");
  d.element(0x0028, 0x0008, "IS", "2");
  d.us(0x0028, 0x0002, 1);
  d.element(0x0028, 0x0004, "CS", "MONOCHROME2");
  d.us(0x0028, 0x0010, 2);
  d.us(0x0028, 0x0011, 2);
  d.us(0x0028, 0x0100, 8);
  d.us(0x0028, 0x0101, 8);
  d.us(0x0028, 0x0102, 7);
  d.us(0x0028, 0x0103, 0);
  orientation.element(0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0");
  shared.sequence(0x0020, 0x9116, {orientation.take()});
  d.sequence(0x5200, 0x9229, {shared.take()});
  std::vector<std::string> frames;
  for (int f = 0; f < 2; ++f) {
    test::DicomWriter position, group;
    position.element(0x0020, 0x0032, "DS", "0\\0\\" + std::to_string(2 * f));
    group.sequence(0x0020, 0x9113, {position.take()});
    frames.push_back(group.take());
  }
  d.sequence(0x5200, 0x9230, frames);
  d.element(0x7FE0, 0x0010, "OB", std::string("\1\2\3\4\5\6\7\10", 8));
  return d.file(test::dicomMetaGroup(sop, "1.2.3.9"));
}

std::string vtiSeed(const std::string& format, const std::string& compressor) {
  const int n = 3 * 2 * 2;
  std::vector<std::uint8_t> voxels(n);
  for (int i = 0; i < n; ++i)
    voxels[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i * 20);
  std::string data;
  if (format == "ascii") {
    for (int i = 0; i < n; ++i) data += std::to_string(i * 20) + " ";
  } else if (compressor.empty()) {
    std::vector<std::uint8_t> all(4 + voxels.size());
    put<std::uint32_t>(all, 0, static_cast<std::uint32_t>(n));
    std::memcpy(all.data() + 4, voxels.data(), voxels.size());
    data = base64(all);
  } else {
    std::vector<std::uint8_t> packed(compressBound(n));
    uLongf size = static_cast<uLongf>(packed.size());
    compress(packed.data(), &size, voxels.data(), n);
    packed.resize(size);
    std::vector<std::uint8_t> header(16);
    put<std::uint32_t>(header, 0, 1), put<std::uint32_t>(header, 4, static_cast<std::uint32_t>(n));
    put<std::uint32_t>(header, 8, static_cast<std::uint32_t>(n));
    put<std::uint32_t>(header, 12, static_cast<std::uint32_t>(size));
    data = base64(header) + base64(packed);
  }
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
         "byte_order=\"LittleEndian\" header_type=\"UInt32\"" +
         (compressor.empty() ? std::string() : " compressor=\"" + compressor + "\"") +
         ">\n<ImageData WholeExtent=\"0 2 0 1 0 1\" Origin=\"1 2 3\" Spacing=\"0.5 1 2\">\n"
         "<Piece Extent=\"0 2 0 1 0 1\">\n<PointData Scalars=\"density\">\n"
         "<DataArray type=\"UInt8\" Name=\"density\" format=\"" +
         format + "\">" + data + "</DataArray>\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
}

}  // namespace

int writeSeedCorpus(const fs::path& root, const fs::path& sourceDir) {
  int count = 0;
  auto dir = [&](const std::string& target) {
    const fs::path d = root / target;
    fs::create_directories(d);
    return d;
  };
  auto seed = [&](const std::string& target, int k) {
    ++count;
    return dir(target) / ("seed-" + std::to_string(k));
  };
  // Workspaces: every shipped one.
  int k = 0;
  for (const auto& e : fs::directory_iterator(sourceDir / "workspaces")) {
    if (e.path().extension() == ".vfw")
      fs::copy_file(e.path(), seed("workspace", k++), fs::copy_options::overwrite_existing);
  }
  k = 0;
  for (const auto& preset : devicePresets())
    save(seed("calibration", k++), calibrationJson(preset.calibration));
  save(seed("nifti", 0), niftiSeed(1, 2, 1));
  save(seed("nifti", 1), niftiSeed(2, 16, 4));
  save(seed("nifti", 2), gzipped(niftiSeed(1, 512, 2)));
  save(seed("mrc", 0), mrcSeed(2, 4, 0));
  save(seed("mrc", 1), mrcSeed(0, 1, 80));
  save(seed("mrc", 2), mrcSeed(6, 2, 0));
  save(seed("vti", 0), vtiSeed("ascii", ""));
  save(seed("vti", 1), vtiSeed("binary", ""));
  save(seed("vti", 2), vtiSeed("binary", "vtkZLibDataCompressor"));
  // Through voxflow's writers: NRRD (raw and gzip), TIFF stacks, images.
  const auto volume = io::generateVolume(io::VolumeGenerator::Blob, {5, 4, 3}, VoxelFormat::U16, 1);
  io::writeNrrdVolume(*volume, seed("nrrd", 0), false);
  io::writeNrrdVolume(*volume, seed("nrrd", 1), true);
  const auto small = io::generateVolume(io::VolumeGenerator::Noise, {4, 3, 2}, VoxelFormat::U8, 2);
  {
    const fs::path tif = scratch() / "seed.tif";
    io::writeTiffStack(*small, tif);
    fs::copy_file(tif, seed("tiff", 0), fs::copy_options::overwrite_existing);
  }
#if __has_include(<nanovdb/NanoVDB.h>)
  // NanoVDB: a small uncompressed grid (two leaves and a constant lower-node tile). Most of its
  // 300 KB is the upper node's fixed table; the fuzzer's mutations reach the nodes and leaves,
  // read whole and by leaves.
  {
    nanovdb::GridBuilder<float> builder(0.0f);
    auto acc = builder.getAccessor();
    for (int i = 0; i < 12; ++i) acc.setValue(nanovdb::Coord(i % 5, i % 3, 9 + i), 0.1f * i);
    for (int z = 0; z < 8; ++z) {
      for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x) acc.setValue(nanovdb::Coord(16 + x, y, z), 2.0f);
      }
    }
    nanovdb::io::writeGrid(seed("nanovdb", 0).string(), builder.getHandle<>(0.5));
  }
#endif
  // .dat names its raw file: the seed names itself (the header is then part of its own data,
  // which the size check rejects) - and a second seed uses a fixed raw file next to it.
  save(seed("dat", 0), std::string("ObjectFileName: in.raw\nRawFile: in.dat\nResolution: 2 2 2\n"
                                   "Format: UCHAR\nSliceThickness: 1 1 1\n"));
  // DICOM: one slice, and an enhanced two-frame image (nested functional-group sequences).
  save(seed("dicom", 0), test::dicomSlice(0, 3, 2, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}));
  save(seed("dicom", 1), enhancedDicomSeed());
  save(seed("metaimage", 0), std::string("ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\n"
                                         "ElementSpacing = 1 1 2\nElementType = MET_UCHAR\n"
                                         "ElementDataFile = LOCAL\n") +
                                 std::string("\x01\x02\x03\x04\x05\x06\x07\x08", 8));
  {
    Image image({5, 4}, PixelFormat::RGBA32F);
    std::vector<float> px(5 * 4 * 4);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<float>(i % 7) / 6.0f;
    image.setColor(px);
    const char* exts[] = {".png", ".exr", ".tif"};
    for (int e = 0; e < 3; ++e) {
      const fs::path file = scratch() / (std::string("seed") + exts[e]);
      io::writeImage(image, file);
      std::ifstream in(file, std::ios::binary);
      std::string bytes((std::istreambuf_iterator<char>(in)), {});
      save(seed("image", e), std::string(1, static_cast<char>(e)) + bytes);
    }
  }
  return count;
}

}  // namespace voxflow::fuzz
