// VTK XML image data through VTK's reader (issue 17): every encoding, compressor, type, byte
// order and header width VTK writes reads back to the same voxels and geometry; hand-written
// inline files (an independent writer); cell data; and hostile sizes refused before VTK
// allocates them, with one message naming the file.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkLongLongArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkShortArray.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkXMLImageDataWriter.h>

#include "reader_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/volume_formats.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/vtk/readers.hpp"

using namespace voxflow;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path d = test::scratchDir("vti_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Registered {
  Registered() { voxflow::vtk::registerReaders(); }
};
const Registered registered;

// The message reading `file` fails with (it must fail, naming the file).
std::string failure(const fs::path& file) {
  try {
    io::readVolume(file);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << file << " was read";
  return "";
}

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// A 5 x 4 x 3 image whose point value at (i, j, k) is i + 5 j + 20 k - 7 (negative for signed
// types), stored as `Array`, placed obliquely.
template <class Array>
vtkSmartPointer<vtkImageData> rampImage(bool cellData) {
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(2, 6, -1, 2, 0, 2);
  image->SetOrigin(10, -20, 5);
  image->SetSpacing(0.5, 1.5, 2.0);
  image->SetDirectionMatrix(0, -1, 0, 1, 0, 0, 0, 0, 1);
  auto a = vtkSmartPointer<Array>::New();
  a->SetName("ramp");
  const int cells = cellData ? 4 * 3 * 2 : 5 * 4 * 3;
  a->SetNumberOfTuples(cells);
  const int nx = cellData ? 4 : 5, ny = cellData ? 3 : 4;
  const bool isSigned = a->GetDataTypeMin() < 0;
  for (int n = 0; n < cells; ++n) {
    const int i = n % nx, j = (n / nx) % ny, k = n / (nx * ny);
    a->SetTuple1(n, i + 5 * j + 20 * k - (isSigned ? 7 : 0));
  }
  if (cellData) {
    image->GetCellData()->SetScalars(a);
  } else {
    image->GetPointData()->SetScalars(a);
  }
  return image;
}

glm::dvec3 centre(const Volume& v, glm::ivec3 i) {
  const glm::dvec3 t = (glm::dvec3(i) + 0.5) / glm::dvec3(v.dimensions());
  return glm::dvec3(v.textureToWorld() * glm::dvec4(t, 1.0));
}

}  // namespace

TEST(VtiReader, EveryEncodingCompressorTypeAndByteOrderVtkWritesReadsBack) {
  const fs::path dir = tempDir("writer");
  int files = 0;
  auto check = [&](vtkImageData* image, const std::string& name, bool cellData, double offset) {
    const glm::ivec3 dims = cellData ? glm::ivec3(4, 3, 2) : glm::ivec3(5, 4, 3);
    for (int mode = 0; mode < 4; ++mode) {
      for (const int compressor : {0, 1, 2, 3}) {
        if (mode == 0 && compressor != 0) continue;  // ascii is never compressed
        for (const bool big : {false, true}) {
          for (const bool header64 : {false, true}) {
            vtkNew<vtkXMLImageDataWriter> w;
            w->SetInputData(image);
            const fs::path file = dir / (name + "_" + std::to_string(files++) + ".vti");
            w->SetFileName(file.c_str());
            if (mode == 0) w->SetDataModeToAscii();
            if (mode == 1) w->SetDataModeToBinary();
            if (mode >= 2) w->SetDataModeToAppended();
            w->SetEncodeAppendedData(mode == 3);
            if (compressor == 0) w->SetCompressorTypeToNone();
            if (compressor == 1) w->SetCompressorTypeToZLib();
            if (compressor == 2) w->SetCompressorTypeToLZ4();
            if (compressor == 3) w->SetCompressorTypeToLZMA();
            w->SetByteOrder(big ? vtkXMLWriter::BigEndian : vtkXMLWriter::LittleEndian);
            w->SetHeaderType(header64 ? vtkXMLWriter::UInt64 : vtkXMLWriter::UInt32);
            ASSERT_EQ(w->Write(), 1) << file;
            SCOPED_TRACE(file.filename().string());
            auto v = io::readVolume(file);
            ASSERT_EQ(v->dimensions(), dims);
            EXPECT_EQ(v->voxelAsDouble(3, 2, 1), 3 + 5 * 2 + 20 - offset);
            EXPECT_EQ(v->voxelAsDouble(0, 0, 0), -offset);
            // Geometry: the first point at Origin + Direction * extent start * spacing (a cell
            // centre half a cell further), axes x -> (0, 1, 0), y -> (-1, 0, 0).
            const glm::dvec3 shift = cellData ? glm::dvec3(0.25, 0.75, 1.0) : glm::dvec3(0.0);
            const glm::dvec3 index = glm::dvec3(2 * 0.5, -1 * 1.5, 0.0) + shift;
            const glm::dvec3 expected =
                glm::dvec3(10, -20, 5) + glm::dvec3(-index.y, index.x, index.z);
            EXPECT_NEAR(glm::length(centre(*v, {0, 0, 0}) - expected), 0.0, 1e-9);
            EXPECT_NEAR(
                glm::length(centre(*v, {1, 0, 0}) - centre(*v, {0, 0, 0}) - glm::dvec3(0, 0.5, 0)),
                0.0, 1e-9);
            EXPECT_EQ(v->source().reader, "VTK vtkXMLImageDataReader");
          }
        }
      }
    }
  };
  check(rampImage<vtkUnsignedCharArray>(false), "u8", false, 0);
  check(rampImage<vtkShortArray>(false), "i16", false, 7);
  check(rampImage<vtkUnsignedShortArray>(false), "u16", false, 0);
  check(rampImage<vtkIntArray>(false), "i32", false, 7);
  check(rampImage<vtkLongLongArray>(false), "i64", false, 7);
  check(rampImage<vtkFloatArray>(false), "f32", false, 7);
  check(rampImage<vtkDoubleArray>(false), "f64", false, 7);
  check(rampImage<vtkFloatArray>(true), "cells", true, 7);
  EXPECT_GT(files, 400);
}

namespace {
std::string base64Of(const std::vector<std::byte>& b) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < b.size(); i += 3) {
    std::uint32_t v = std::to_integer<std::uint32_t>(b[i]) << 16;
    if (i + 1 < b.size()) v |= std::to_integer<std::uint32_t>(b[i + 1]) << 8;
    if (i + 2 < b.size()) v |= std::to_integer<std::uint32_t>(b[i + 2]);
    out += a[(v >> 18) & 63];
    out += a[(v >> 12) & 63];
    out += i + 1 < b.size() ? a[(v >> 6) & 63] : '=';
    out += i + 2 < b.size() ? a[v & 63] : '=';
  }
  return out;
}

template <class T>
std::vector<std::byte> bytesOf(const std::vector<T>& v) {
  std::vector<std::byte> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

std::string vti(const std::string& dataArray, const char* compressor) {
  return std::string(
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\" "
             "byte_order=\"LittleEndian\" header_type=\"UInt32\"") +
         (compressor ? std::string(" compressor=\"") + compressor + "\"" : "") +
         ">\n<ImageData WholeExtent=\"0 3 0 2 0 1\" Origin=\"10 20 30\" Spacing=\"2 3 4\" "
         "Direction=\"1 0 0 0 1 0 0 0 1\">\n<Piece Extent=\"0 3 0 2 0 1\">\n<PointData "
         "Scalars=\"v\">\n" +
         dataArray + "\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
}
}  // namespace

TEST(VtiReader, ReadsAsciiRawAndCompressedInlineData) {
  const fs::path dir = tempDir("inline");
  std::vector<std::uint16_t> values(24);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint16_t>(i * 7);
  // ascii
  std::string ascii;
  for (auto v : values) ascii += std::to_string(v) + " ";
  std::ofstream(dir / "a.vti") << vti(
      "<DataArray type=\"UInt16\" Name=\"v\" format=\"ascii\">" + ascii + "</DataArray>", nullptr);
  // raw binary: a UInt32 byte count, then the data, one base64 stream
  std::vector<std::byte> raw(4);
  const std::uint32_t n = 48;
  std::memcpy(raw.data(), &n, 4);
  const auto data = bytesOf(values);
  raw.insert(raw.end(), data.begin(), data.end());
  std::ofstream(dir / "r.vti") << vti(
      "<DataArray type=\"UInt16\" Name=\"v\" format=\"binary\">" + base64Of(raw) + "</DataArray>",
      nullptr);
  // zlib: a block header (1 block of 48 bytes) and the compressed block, two base64 streams
  std::vector<std::byte> packed(compressBound(48));
  uLongf packedSize = static_cast<uLongf>(packed.size());
  compress(reinterpret_cast<Bytef*>(packed.data()), &packedSize,
           reinterpret_cast<const Bytef*>(data.data()), 48);
  packed.resize(packedSize);
  const std::vector<std::uint32_t> header{1, 48, 48, static_cast<std::uint32_t>(packedSize)};
  std::ofstream(dir / "z.vti") << vti("<DataArray type=\"UInt16\" Name=\"v\" format=\"binary\">" +
                                          base64Of(bytesOf(header)) + base64Of(packed) +
                                          "</DataArray>",
                                      "vtkZLibDataCompressor");
  for (const char* name : {"a.vti", "r.vti", "z.vti"}) {
    auto v = io::readVolume(dir / name);
    EXPECT_EQ(v->dimensions(), glm::ivec3(4, 3, 2)) << name;
    EXPECT_EQ(v->format(), VoxelFormat::U16) << name;
    EXPECT_EQ(v->voxelAsDouble(3, 2, 1), 23.0 * 7) << name;
    EXPECT_EQ(v->spacing(), glm::dvec3(2, 3, 4)) << name;
    // The first point (a voxel centre) sits at Origin.
    const glm::dvec3 first(v->textureToWorld() * glm::dvec4(0.5 / 4, 0.5 / 3, 0.5 / 2, 1.0));
    EXPECT_NEAR(glm::length(first - glm::dvec3(10, 20, 30)), 0.0, 1e-9) << name;
  }
  std::ofstream(dir / "bad.vti") << vti(
      "<DataArray type=\"Float128\" Name=\"v\" format=\"ascii\">1</DataArray>", nullptr);
  EXPECT_THROW(io::readVolume(dir / "bad.vti"), Error);
  std::ofstream(dir / "notvti.vti") << "<VTKFile type=\"PolyData\"></VTKFile>";
  EXPECT_THROW(io::readVolume(dir / "notvti.vti"), Error);
}

// Hostile sizes: refused before VTK allocates, with one message naming the file.
TEST(VtiReader, SizesTheFileCannotHoldAreRefusedBeforeVtkAllocates) {
  const fs::path dir = tempDir("hostile");
  const test::BudgetScope budget(std::uint64_t{64} << 20);
  auto image = [](const std::string& vtkAttributes, const std::string& extent,
                  const std::string& array) {
    return "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
           "byte_order=\"LittleEndian\"" +
           vtkAttributes + ">\n<ImageData WholeExtent=\"" + extent +
           "\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"" + extent +
           "\">\n<PointData Scalars=\"s\">\n" + array +
           "\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
  };
  // Extents whose voxel count wraps 64 bits, outside int range, or beyond the budget.
  writeText(dir / "wrap.vti",
            image("", "0 2097151 0 2097151 0 4194303",
                  "<DataArray Name=\"s\" type=\"Float32\" format=\"ascii\">1 2 3</DataArray>"));
  writeText(dir / "huge.vti",
            image("", "0 1e30 0 1 0 1",
                  "<DataArray Name=\"s\" type=\"UInt8\" format=\"ascii\">1</DataArray>"));
  writeText(dir / "budget.vti",
            image("", "0 1023 0 1023 0 1023",
                  "<DataArray Name=\"s\" type=\"Float32\" format=\"ascii\">1</DataArray>"));
  // 512 KB of ascii voxels claimed by a few bytes.
  writeText(dir / "ascii.vti",
            image("", "0 127 0 63 0 63",
                  "<DataArray Name=\"s\" type=\"UInt8\" format=\"ascii\">1 2</DataArray>"));
  // A block header claiming 2^40 compressed blocks, in 1 KB (inline and appended).
  writeText(dir / "blocks.vti",
            image(" compressor=\"vtkZLibDataCompressor\" header_type=\"UInt64\"", "0 7 0 7 0 7",
                  "<DataArray Name=\"s\" type=\"UInt8\" format=\"binary\">AAAAAAAAAQA=" +
                      std::string(900, 'A') + "</DataArray>"));
  {
    std::string appended =
        image(" compressor=\"vtkZLibDataCompressor\" header_type=\"UInt32\"", "0 7 0 7 0 7",
              "<DataArray Name=\"s\" type=\"UInt8\" format=\"appended\" offset=\"0\"/>");
    appended.insert(appended.find("</VTKFile>"), "<AppendedData encoding=\"raw\">\n_");
    const std::uint32_t words[3] = {0x40000000u, 512u, 512u};
    appended.insert(appended.find("</VTKFile>"),
                    std::string(reinterpret_cast<const char*>(words), 12) + std::string(64, '\0') +
                        "\n</AppendedData>\n");
    writeText(dir / "appended_blocks.vti", appended);
  }
  // A raw appended array claiming 1 GB in a small file, and a size word beyond the file.
  {
    std::string raw =
        image(" header_type=\"UInt32\"", "0 7 0 7 0 7",
              "<DataArray Name=\"s\" type=\"UInt8\" format=\"appended\" offset=\"0\"/>");
    const std::uint32_t size = 0x40000000u;
    raw.insert(raw.find("</VTKFile>"), "<AppendedData encoding=\"raw\">\n_" +
                                           std::string(reinterpret_cast<const char*>(&size), 4) +
                                           std::string(512, 'x') + "\n</AppendedData>\n");
    writeText(dir / "raw_claim.vti", raw);
  }
  for (const char* name : {"wrap.vti", "huge.vti", "budget.vti", "ascii.vti", "blocks.vti",
                           "appended_blocks.vti", "raw_claim.vti"}) {
    SCOPED_TRACE(name);
    const std::string m = failure(dir / name);
    EXPECT_TRUE(m.find("overflow") != std::string::npos ||
                m.find("integers") != std::string::npos ||
                m.find("memory budget") != std::string::npos ||
                m.find("more than the file can hold") != std::string::npos ||
                m.find("do not fit") != std::string::npos)
        << m;
  }
  // Not a file, empty, truncated, other data sets, several components.
  if (fs::exists("/dev/zero")) {
    fs::create_symlink("/dev/zero", dir / "zero.vti");
    failure(dir / "zero.vti");
  }
  writeText(dir / "empty.vti", "");
  failure(dir / "empty.vti");
  writeText(dir / "poly.vti", "<VTKFile type=\"PolyData\"></VTKFile>");
  failure(dir / "poly.vti");
  {
    auto ramp = rampImage<vtkFloatArray>(false);
    vtkNew<vtkXMLImageDataWriter> w;
    w->SetInputData(ramp);
    w->SetFileName((dir / "whole.vti").c_str());
    w->SetDataModeToAppended();
    w->SetEncodeAppendedData(false);
    ASSERT_EQ(w->Write(), 1);
    test::writeTruncated(dir / "whole.vti", dir / "cut.vti", 0.8);
    failure(dir / "cut.vti");
    auto vectors = vtkSmartPointer<vtkImageData>::New();
    vectors->SetDimensions(2, 2, 2);
    auto a = vtkSmartPointer<vtkFloatArray>::New();
    a->SetNumberOfComponents(3);
    a->SetNumberOfTuples(8);
    a->FillValue(1.0f);
    vectors->GetPointData()->SetScalars(a);
    vtkNew<vtkXMLImageDataWriter> v;
    v->SetInputData(vectors);
    v->SetFileName((dir / "vectors.vti").c_str());
    ASSERT_EQ(v->Write(), 1);
    const std::string m = failure(dir / "vectors.vti");
    EXPECT_NE(m.find("3 components"), std::string::npos) << m;
    // With a choice: a component, or the magnitude (sqrt 3).
    io::ReadOptions pick;
    pick.component = io::ComponentChoice::parse("2");
    EXPECT_EQ(io::readVolume(dir / "vectors.vti", pick)->voxelAsDouble(0), 1.0);
    pick.component = io::ComponentChoice::parse("magnitude");
    EXPECT_FLOAT_EQ(static_cast<float>(io::readVolume(dir / "vectors.vti", pick)->voxelAsDouble(7)),
                    std::sqrt(3.0f));
  }
}

// The stored fuzz inputs of the vtk module's formats end in a clean accept or one
// voxflow::Error (tests/fuzz/regressions; the normal suite cannot load the module).
TEST(VtiReader, StoredFuzzInputsOfTheVtkFormatsEndCleanly) {
  const fs::path root = fs::path(VOXFLOW_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  const fs::path dir = tempDir("regressions");
  int replayed = 0;
  for (const auto& [target, extension] :
       std::vector<std::pair<std::string, std::string>>{{"vti", ".vti"}, {"metaimage", ".mha"}}) {
    if (!fs::exists(root / target)) continue;
    for (const auto& e : fs::directory_iterator(root / target)) {
      if (e.path().filename() == "README.md") continue;
      SCOPED_TRACE(e.path().string());
      const fs::path copy = dir / ("in" + extension);
      fs::copy_file(e.path(), copy, fs::copy_options::overwrite_existing);
      try {
        io::readVolume(copy);
      } catch (const Error&) {
      }
      ++replayed;
    }
  }
  EXPECT_GT(replayed, 0);
}

// The frog from `make data` (pyvista's frog_tissues.vti).
TEST(VtiReader, TheFetchedFrogReadsAsItsPackageDescribes) {
  const char* env = std::getenv("VOXFLOW_DATA");
  const fs::path data =
      env ? fs::path(env)
          : fs::path(std::getenv("HOME") ? std::getenv("HOME") : "/") / ".cache/voxflow/data";
  if (!fs::exists(data / "frog_tissues.vti"))
    GTEST_SKIP() << "no data in " << data << " (make data)";
  auto frog = io::readVolume(data / "frog_tissues.vti");
  EXPECT_EQ(frog->dimensions(), glm::ivec3(500, 470, 136));
  EXPECT_EQ(frog->dataRange().max, 29.0);
  EXPECT_EQ(frog->spacing(), glm::dvec3(1, 1, 1.5));
}

// An RGB (unsigned char, 3 components) image as VTK writes it: an error without a choice,
// the colour kept with `component: colour` (the luminance the scalar), one channel by index.
TEST(VtiReader, RgbPointDataKeepsItsColour) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(4, 3, 2);
  vtkNew<vtkUnsignedCharArray> rgb;
  rgb->SetNumberOfComponents(3);
  rgb->SetNumberOfTuples(24);
  for (int i = 0; i < 24; ++i) {
    rgb->SetTypedComponent(i, 0, static_cast<unsigned char>(10 * i));
    rgb->SetTypedComponent(i, 1, static_cast<unsigned char>(200));
    rgb->SetTypedComponent(i, 2, static_cast<unsigned char>(240 - 10 * i));
  }
  rgb->SetName("rgb");
  image->GetPointData()->SetScalars(rgb);
  const fs::path file = tempDir("rgb") / "rgb.vti";
  vtkNew<vtkXMLImageDataWriter> w;
  w->SetInputData(image);
  w->SetFileName(file.c_str());
  ASSERT_EQ(w->Write(), 1);
  std::string plain;
  try {
    io::readVolume(file);
  } catch (const Error& e) {
    plain = e.what();
  }
  EXPECT_NE(plain.find("3 components per voxel"), std::string::npos) << plain;
  io::ReadOptions colour;
  colour.component = io::ComponentChoice::parse("colour");
  const auto v = io::readVolume(file, colour);
  ASSERT_TRUE(v->hasColour());
  EXPECT_EQ(v->colour()[4 * 5], 50);
  EXPECT_EQ(v->colour()[4 * 5 + 1], 200);
  EXPECT_EQ(v->colour()[4 * 5 + 2], 190);
  EXPECT_NEAR(v->voxelAsDouble(std::size_t{5}), 0.2126 * 50 + 0.7152 * 200 + 0.0722 * 190, 1e-3);
  io::ReadOptions blue;
  blue.component = io::ComponentChoice::parse("2");
  EXPECT_EQ(io::readVolume(file, blue)->voxelAsDouble(std::size_t{5}), 190.0);
}
