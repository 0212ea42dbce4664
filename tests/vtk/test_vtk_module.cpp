// The optional vtk module: vtkImageData conversion, the VTK readers (in-process and as the
// run-time module the voxflow program loads), and vtkVoxflowVolumeMapper inside VTK's rendering
// against voxflow's CPU reference renderer, with depth compositing against VTK geometry.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkMetaImageWriter.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPlaneSource.h>
#include <vtkPointData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkStructuredPointsWriter.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLImageDataWriter.h>
#include <glm/gtc/matrix_transform.hpp>

#include "dicom_test_writer.hpp"
#include "reader_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/raycasting/raycaster_base.hpp"
#include "voxflow/reference/reference_renderer.hpp"
#include "voxflow/vtk/host_raycaster.hpp"
#include "voxflow/vtk/image_data.hpp"
#include "voxflow/vtk/offscreen_window.hpp"
#include "voxflow/vtk/readers.hpp"
#include "voxflow/vtk/vtkVoxflowVolumeMapper.h"

using namespace voxflow;
namespace vvtk = voxflow::vtk;  // VTK has a namespace vtk of its own
namespace fs = std::filesystem;

namespace {

std::shared_ptr<Volume> orientedVolume() {
  auto v = io::generateVolume(io::VolumeGenerator::Blob, {12, 9, 7}, VoxelFormat::U16, 3);
  v->setSpacing({0.5, 1.0, 2.0});
  glm::dmat4 m = glm::rotate(glm::dmat4(1.0), 0.4, glm::normalize(glm::dvec3(1, 2, 3)));
  m[3] = glm::dvec4(3.0, -1.0, 2.5, 1.0);
  v->setModelMatrix(m);
  return v;
}

// World position of voxel (i, j, k)'s centre in voxflow.
glm::dvec3 voxelCentre(const Volume& v, int i, int j, int k) {
  const glm::dvec3 t = (glm::dvec3(i, j, k) + 0.5) / glm::dvec3(v.dimensions());
  return glm::dvec3(v.textureToWorld() * glm::dvec4(t, 1.0));
}

// DICOM's and MetaImage's patient frame (LPS) to voxflow's world (RAS): docs/conventions.md §8.
glm::dvec3 lpsToRas(const glm::dvec3& p) {
  return {-p.x, -p.y, p.z};
}

// `b` holds `a`'s voxels at the same place; `aFrameToB` maps a's world positions to b's (for
// `a` written in LPS and read back by io::readVolume into RAS).
void expectSameVoxelsAndGeometry(const Volume& a, const Volume& b,
                                 glm::dvec3 (*aFrameToB)(const glm::dvec3&) = nullptr) {
  ASSERT_EQ(a.dimensions(), b.dimensions());
  ASSERT_EQ(a.format(), b.format());
  ASSERT_EQ(a.byteSize(), b.byteSize());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.byteSize()));
  const glm::ivec3 n = a.dimensions() - 1;
  for (const glm::ivec3 c : {glm::ivec3(0), n, glm::ivec3(n.x, 0, n.z), glm::ivec3(0, n.y, 0)}) {
    glm::dvec3 pa = voxelCentre(a, c.x, c.y, c.z);
    if (aFrameToB) pa = aFrameToB(pa);
    const glm::dvec3 pb = voxelCentre(b, c.x, c.y, c.z);
    EXPECT_NEAR(glm::length(pa - pb), 0.0, 1e-9) << c.x << " " << c.y << " " << c.z;
  }
}

fs::path tempDir(const std::string& name) {
  const fs::path d = test::scratchDir("vtk_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(VtkImageData, BothWaysWithoutCopyingAndWithTheSameGeometry) {
  auto volume = orientedVolume();
  auto image = vvtk::imageDataFromVolume(volume);
  // Borrowed: VTK's scalars are the volume's voxels.
  EXPECT_EQ(image->GetScalarPointer(), static_cast<const void*>(volume->data()));
  // VTK's point (i, j, k) is voxflow's voxel centre.
  for (const glm::ivec3 c : {glm::ivec3(0), glm::ivec3(11, 8, 6), glm::ivec3(5, 0, 3)}) {
    double ijk[3] = {double(c.x), double(c.y), double(c.z)}, xyz[3];
    image->TransformContinuousIndexToPhysicalPoint(ijk, xyz);
    const glm::dvec3 p = voxelCentre(*volume, c.x, c.y, c.z);
    EXPECT_NEAR(glm::length(glm::dvec3(xyz[0], xyz[1], xyz[2]) - p), 0.0, 1e-9);
  }
  auto back = vvtk::volumeFromImageData(image);
  EXPECT_TRUE(back->borrowsData());
  EXPECT_EQ(back->data(), volume->data());
  expectSameVoxelsAndGeometry(*volume, *back);
  EXPECT_THROW(back->mutableData(), Error);
  // Lifetimes: each side keeps the voxels alive for the other.
  const std::vector<std::byte> copy(volume->data(), volume->data() + volume->byteSize());
  volume.reset();
  image = nullptr;
  EXPECT_EQ(0, std::memcmp(back->data(), copy.data(), copy.size()));
  // A copy of a borrowed volume shares the voxels and their owner.
  Volume shared(*back);
  EXPECT_EQ(shared.data(), back->data());
}

TEST(VtkImageData, OtherTypesAndComponentsAreConvertedAndErrorsAreClear) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(3, 2, 2);
  image->SetSpacing(1, 2, 3);
  vtkNew<vtkDoubleArray> array;
  array->SetNumberOfComponents(2);
  array->SetNumberOfTuples(12);
  for (int i = 0; i < 12; ++i) {
    array->SetComponent(i, 0, i);
    array->SetComponent(i, 1, -0.5 * i);
  }
  image->GetPointData()->SetScalars(array);
  auto v = vvtk::volumeFromImageData(image, 1);
  EXPECT_FALSE(v->borrowsData());
  EXPECT_EQ(v->format(), VoxelFormat::F32);
  EXPECT_FLOAT_EQ(reinterpret_cast<const float*>(v->data())[7], -3.5f);
  EXPECT_EQ(v->spacing(), glm::dvec3(1, 2, 3));
  EXPECT_THROW(vvtk::volumeFromImageData(image, 2), Error);
  vtkNew<vtkImageData> empty;
  EXPECT_THROW(vvtk::volumeFromImageData(empty), Error);
  try {
    vvtk::volumeFromImageData(image, 0, "density");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("density"), std::string::npos) << e.what();
  }
}

TEST(VtkReaders, MetaImageAndLegacyVtkFilesReadBackExactly) {
  vvtk::registerReaders();
  const fs::path dir = tempDir("readers");
  // MetaImage keeps origin and spacing (VTK 9.1 writes no direction): an axis-aligned volume.
  auto volume = io::generateVolume(io::VolumeGenerator::Blob, {12, 9, 7}, VoxelFormat::U16, 3);
  volume->setSpacing({0.5, 1.0, 2.0});
  volume->setModelMatrix(glm::translate(glm::dmat4(1.0), glm::dvec3(3.0, -1.0, 2.5)));
  auto image = vvtk::imageDataFromVolume(volume);
  for (const char* name : {"v.mha", "v.mhd"}) {
    vtkNew<vtkMetaImageWriter> writer;
    writer->SetInputData(image);
    writer->SetFileName((dir / name).c_str());
    writer->SetCompression(std::string(name) == "v.mha");
    writer->Write();
    auto read = io::readVolume(dir / name);
    expectSameVoxelsAndGeometry(*volume, *read, lpsToRas);
    EXPECT_EQ(read->source().frame, AnatomicalFrame::LPS);
    EXPECT_TRUE(read->source().convertedToVoxflowWorld);
  }
  vtkNew<vtkStructuredPointsWriter> legacy;
  legacy->SetInputData(image);
  legacy->SetFileName((dir / "v.vtk").c_str());
  legacy->SetFileTypeToBinary();
  legacy->Write();
  expectSameVoxelsAndGeometry(*volume, *io::readVolume(dir / "v.vtk"));

  // Malformed files: one clear error naming the file.
  std::ofstream(dir / "bad.vtk") << "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\n";
  std::ofstream(dir / "bad.mha") << "this is not a header\n";
  test::writeTruncated(dir / "v.mha", dir / "short.mha", 0.5);
  for (const char* name : {"bad.vtk", "bad.mha", "short.mha", "missing.mhd"}) {
    test::expectReadErrorNamingTheFile([](const fs::path& f) { io::readVolume(f); }, dir / name);
  }
}

TEST(VtkReaders, TheVoxflowProgramLoadsTheVtkModuleWhenAWorkspaceReadsAVtkFormat) {
  const fs::path dir = tempDir("module");
  auto volume = io::generateVolume(io::VolumeGenerator::Blob, {24, 24, 24}, VoxelFormat::U8, 1);
  vtkNew<vtkMetaImageWriter> writer;
  writer->SetInputData(vvtk::imageDataFromVolume(volume));
  writer->SetFileName((dir / "blobs.mha").c_str());
  writer->Write();
  const std::string command = std::string(VOXFLOW_PROGRAM) + " run " + VOXFLOW_SOURCE_DIR +
                              "/workspaces/default.vfw --set source.mode=file --set source.file=" +
                              (dir / "blobs.mha").string() + " --set eep.imageSize=[64,64] -q -o " +
                              (dir / "out.png").string() + " 2>" + (dir / "err.txt").string();
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  EXPECT_TRUE(fs::exists(dir / "out.png"));
  std::ifstream err(dir / "err.txt");
  std::string text((std::istreambuf_iterator<char>(err)), {});
  EXPECT_EQ(text, "");
}

namespace {

// One VTK scene on a voxflow EGL context: a volume through vtkVoxflowVolumeMapper, optionally an
// opaque square facing the camera at height z.
struct VtkScene {
  std::shared_ptr<gl::Context> context = gl::Context::create(gl::Backend::Egl);
  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkVoxflowVolumeMapper> mapper;
  vtkNew<vtkVolume> volume;
  vtkNew<vtkVolumeProperty> property;
  vtkNew<vtkPiecewiseFunction> opacity;
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPlaneSource> plane;
  vtkNew<vtkActor> planeActor;
  vtkSmartPointer<vtkImageData> image;
  static constexpr int kSize = 96;

  VtkScene(std::shared_ptr<Volume> v, const std::string& caster) {
    window = vvtk::makeOffscreenWindow(*context, {kSize, kSize});
    image = vvtk::imageDataFromVolume(v);
    double range[2];
    image->GetScalarRange(range);
    opacity->AddPoint(range[0], 0.0);
    opacity->AddPoint(range[0] + 0.3 * (range[1] - range[0]), 0.0);
    opacity->AddPoint(range[1], 0.5);
    color->AddRGBPoint(range[0], 0.2, 0.4, 1.0);
    color->AddRGBPoint(range[1], 1.0, 0.9, 0.3);
    property->SetScalarOpacity(opacity);
    property->SetColor(color);
    property->SetScalarOpacityUnitDistance(0.1);
    property->SetInterpolationTypeToLinear();  // VTK's default is nearest
    mapper->SetVoxflowContext(context);
    mapper->SetRaycaster(caster.c_str());
    mapper->SetSamplingRate(4);
    mapper->SetInputData(image);
    volume->SetMapper(mapper);
    volume->SetProperty(property);
    renderer->AddVolume(volume);
    renderer->SetBackground(0.1, 0.2, 0.3);
    window->AddRenderer(renderer);
    vtkCamera* cam = renderer->GetActiveCamera();
    cam->SetPosition(0.3, 0.4, 3.0);
    cam->SetFocalPoint(0, 0, 0);
    cam->SetViewUp(0, 1, 0);
    cam->SetViewAngle(35);
    cam->SetClippingRange(0.5, 10);
    vtkNew<vtkPolyDataMapper> planeMapper;
    planeMapper->SetInputConnection(plane->GetOutputPort());
    planeActor->SetMapper(planeMapper);
    planeActor->GetProperty()->SetColor(1.0, 0.0, 0.0);
    planeActor->GetProperty()->SetLighting(false);
  }
  void placePlane(double z) {
    plane->SetOrigin(-2, -2, z);
    plane->SetPoint1(2, -2, z);
    plane->SetPoint2(-2, 2, z);
    if (!renderer->HasViewProp(planeActor)) renderer->AddActor(planeActor);
  }
  // RGB in [0,1], rows bottom-up.
  std::vector<glm::dvec3> render() {
    window->Render();
    EXPECT_STREQ(mapper->GetLastError(), "");
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    const auto* p = static_cast<const unsigned char*>(grab->GetOutput()->GetScalarPointer());
    std::vector<glm::dvec3> out(kSize * kSize);
    for (std::size_t i = 0; i < out.size(); ++i) {
      out[i] = glm::dvec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]) / 255.0;
    }
    return out;
  }
};

// Mean and largest RGB distance (/sqrt 3) of VTK's picture from the premultiplied reference
// composited over `bg`.
struct PictureError {
  double mean = 0, worst = 0;
};
PictureError errorAgainst(const std::vector<glm::dvec3>& picture, const std::vector<double>& ref,
                          const glm::dvec3& bg) {
  PictureError e;
  for (std::size_t i = 0; i < picture.size(); ++i) {
    const glm::dvec3 expected =
        glm::dvec3(ref[4 * i], ref[4 * i + 1], ref[4 * i + 2]) + (1.0 - ref[4 * i + 3]) * bg;
    const double d = glm::length(picture[i] - expected) / std::sqrt(3.0);
    e.mean += d / static_cast<double>(picture.size());
    e.worst = std::max(e.worst, d);
  }
  return e;
}

}  // namespace

class VtkMapperTest : public ::testing::TestWithParam<std::string> {};

TEST_P(VtkMapperTest, EqualsTheReferenceRendererAndCompositesWithVtkGeometryByDepth) {
  auto v = io::generateVolume(io::VolumeGenerator::Blob, {32, 32, 32}, VoxelFormat::U8, 2);
  v->setSpacing(glm::dvec3(1.0 / 32));
  v->setModelMatrix(glm::translate(glm::dmat4(1.0), glm::dvec3(-0.5)));
  VtkScene scene(v, GetParam());
  const auto alone = scene.render();

  // The independent reference: voxflow's CPU renderer with the ray caster's own description
  // (camera from VTK's, transfer function from VTK's, transparent background), composited over
  // VTK's background.
  const auto* caster = dynamic_cast<const ReferenceComparable*>(
      scene.mapper->GetHostRaycaster().network().find("raycaster"));
  ASSERT_NE(caster, nullptr);
  const RenderDescription d = caster->renderDescription();
  ASSERT_EQ(d.imageSize, glm::ivec2(VtkScene::kSize));
  reference::ReferenceOptions opt;
  opt.samplingRate = 16;
  const std::vector<double> ref = reference::renderReference(d, opt);
  int covered = 0;
  for (std::size_t i = 0; i < alone.size(); ++i) covered += ref[4 * i + 3] > 0.05;
  EXPECT_GT(covered, 500);
  const PictureError e = errorAgainst(alone, ref, glm::dvec3(0.1, 0.2, 0.3));
  EXPECT_LT(e.mean, 1.0 / 255.0);
  EXPECT_LT(e.worst, 8.0 / 255.0);

  // An opaque red square in front of the volume hides it; behind it, the volume composites over
  // red exactly as over the background; through the middle, in between.
  scene.placePlane(0.9);
  for (const auto& p : scene.render()) {
    ASSERT_NEAR(glm::length(p - glm::dvec3(1, 0, 0)), 0.0, 1.5 / 255.0);
  }
  scene.placePlane(-0.9);
  const auto behind = scene.render();
  EXPECT_LT(errorAgainst(behind, ref, glm::dvec3(1, 0, 0)).worst, 8.0 / 255.0);
  scene.placePlane(0.0);
  const auto middle = scene.render();
  // voxflow leaves VTK's GL state as it found it: the next frame is the same picture.
  EXPECT_EQ(scene.render(), middle);
  // Settings survive VTK releasing the graphics resources (a renderer moving windows).
  scene.mapper->SetRaycasterProperty("ertThreshold=0.5");
  scene.mapper->ReleaseGraphicsResources(scene.window);
  auto* caster2 = scene.mapper->GetHostRaycaster().network().find("raycaster");
  EXPECT_FLOAT_EQ(static_cast<FloatProperty*>(caster2->property("ertThreshold"))->get(), 0.5f);
  EXPECT_FLOAT_EQ(static_cast<FloatProperty*>(caster2->property("samplingRate"))->get(), 4.0f);
  int between = 0;
  for (std::size_t i = 0; i < middle.size(); ++i) {
    // Where the volume is dense in front of the middle, less red shows than behind the volume.
    if (ref[4 * i + 3] > 0.3 && middle[i].r > behind[i].r + 0.02) ++between;
  }
  EXPECT_GT(between, 50);
}

INSTANTIATE_TEST_SUITE_P(Casters, VtkMapperTest,
                         ::testing::Values("VolumeRaycaster", "OctreeRaycaster", "BvhRaycaster"));

// Pre-integrated classification inside VTK: set on the mapper like any ray-caster property, it
// reaches the ray caster, and the picture matches the reference renderer pre-integrated too.
TEST(VtkMapperPreIntegrated, EqualsTheReferenceRenderer) {
  auto v = io::generateVolume(io::VolumeGenerator::Blob, {32, 32, 32}, VoxelFormat::U8, 2);
  v->setSpacing(glm::dvec3(1.0 / 32));
  v->setModelMatrix(glm::translate(glm::dmat4(1.0), glm::dvec3(-0.5)));
  VtkScene scene(v, "OctreeRaycaster");
  scene.mapper->SetRaycasterProperty("classification=preintegrated");
  const auto image = scene.render();
  const auto* caster = dynamic_cast<const ReferenceComparable*>(
      scene.mapper->GetHostRaycaster().network().find("raycaster"));
  ASSERT_NE(caster, nullptr);
  const RenderDescription d = caster->renderDescription();
  EXPECT_EQ(d.classification, Classification::PreIntegrated);
  reference::ReferenceOptions opt;
  opt.samplingRate = 16;
  const std::vector<double> ref = reference::renderReference(d, opt);
  const PictureError e = errorAgainst(image, ref, glm::dvec3(0.1, 0.2, 0.3));
  EXPECT_LT(e.mean, 1.0 / 255.0);
  EXPECT_LT(e.worst, 8.0 / 255.0);
}

TEST(VtkEmbed, ShowsAVtiWithOutlineAndAxesAndWritesAPng) {
  const fs::path dir = tempDir("embed");
  auto v = io::generateVolume(io::VolumeGenerator::Blob, {40, 32, 24}, VoxelFormat::U8, 5);
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetInputData(vvtk::imageDataFromVolume(v));
  writer->SetFileName((dir / "blobs.vti").c_str());
  writer->Write();
  const fs::path png = dir / "embed.png";
  const std::string command = std::string(VOXFLOW_VTK_EMBED) + " " + (dir / "blobs.vti").string() +
                              " -o " + png.string() + " --size 160x120 2>" +
                              (dir / "log.txt").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(png.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  int dims[3];
  image->GetDimensions(dims);
  ASSERT_EQ(dims[0], 160);
  ASSERT_EQ(dims[1], 120);
  // The outline's colour (1, 0.8, 0.2), the volume's grey and the background all appear.
  int outline = 0, volume = 0, background = 0;
  const auto* p = static_cast<const unsigned char*>(image->GetScalarPointer());
  const int channels = image->GetNumberOfScalarComponents();
  for (int i = 0; i < dims[0] * dims[1]; ++i) {
    const int r = p[channels * i], g = p[channels * i + 1], b = p[channels * i + 2];
    outline += r > 200 && g > 150 && g < 230 && b < 90;
    volume += std::abs(r - g) < 6 && std::abs(g - b) < 6 && r > 60;
    background += r < 30 && g < 30 && b < 35;
  }
  EXPECT_GT(outline, 100);
  EXPECT_GT(volume, 200);
  EXPECT_GT(background, 2000);
  std::ifstream log(dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  EXPECT_NE(text.find("ms per frame"), std::string::npos) << text;
  // A missing input is one clear error and a non-zero exit.
  EXPECT_NE(std::system((std::string(VOXFLOW_VTK_EMBED) + " " + (dir / "none.vti").string() +
                         " -o " + png.string() + " 2>/dev/null")
                            .c_str()),
            0);
  // So is a ray caster that does not exist, even though later settings work (the mapper keeps
  // the first failed setting; it once logged and rendered with the default caster, exit 0),
  // and the earlier image stays as it was.
  auto slurp = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  const std::string before = slurp(png);
  const std::string bad = std::string(VOXFLOW_VTK_EMBED) + " " + (dir / "blobs.vti").string() +
                          " -o " + png.string() + " --raycaster Nope 2>" +
                          (dir / "bad.txt").string();
  const int status = std::system(bad.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  const std::string badText = slurp(dir / "bad.txt");
  EXPECT_NE(badText.find("Nope"), std::string::npos) << badText;
  EXPECT_EQ(slurp(png), before);
}

using test::writeDicomSlice;

// An asymmetric "anatomy" for the world-frame test: a bright block in one corner of a ramp, so
// that a mirrored or rotated placement changes the picture.
std::uint16_t anatomyValue(int i, int j, int k) {
  const bool block = i >= 7 && j <= 3 && k >= 2;
  return static_cast<std::uint16_t>(block ? 4000 : 40 * i + 60 * j + 100 * k);
}

TEST(WorldFrame, TheSameAnatomyRendersTheSameInEveryFormat) {
  // One volume written as a DICOM series and a MetaImage (both LPS), a NRRD in LPS, a NRRD in
  // RAS and a NIfTI (RAS): through one workspace and one camera, all five pictures are equal
  // (docs/conventions.md §8). Oblique axes, so that no axis flip goes unseen.
  const fs::path dir = tempDir("world_frame");
  const int cols = 12, rows = 10, slices = 6;
  const glm::dvec3 row = glm::normalize(glm::dvec3(0.8, 0.6, 0.0));
  const glm::dvec3 col(0.0, 0.0, -1.0);
  const glm::dvec3 normal = glm::cross(row, col);
  const glm::dvec3 originLps(10.0, -20.0, 30.0);
  const glm::dvec3 step[3] = {row * 0.8, col * 0.6, normal * 2.5};  // LPS, per index
  fs::create_directories(dir / "series");
  for (int k = 0; k < slices; ++k) {
    writeDicomSlice(dir / "series" / ("s" + std::to_string(k) + ".dcm"), k, cols, rows, row, col,
                    originLps, anatomyValue);
  }
  std::string voxels;
  for (int k = 0; k < slices; ++k)
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i) {
        const std::uint16_t v = anatomyValue(i, j, k);
        voxels.append(reinterpret_cast<const char*>(&v), 2);
      }
  auto vec = [](const glm::dvec3& v, const char* sep) {
    std::ostringstream o;
    o.precision(17);
    o << v.x << sep << v.y << sep << v.z;
    return o.str();
  };
  {
    std::ofstream mha(dir / "anatomy.mha", std::ios::binary);
    mha << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           "CompressedData = False\nTransformMatrix = "
        << vec(row, " ") << " " << vec(col, " ") << " " << vec(normal, " ")
        << "\nOffset = " << vec(originLps, " ")
        << "\nElementSpacing = 0.8 0.6 2.5\nDimSize = 12 10 6\nElementType = MET_USHORT\n"
           "ElementDataFile = LOCAL\n"
        << voxels;
  }
  auto nrrd = [&](const fs::path& file, const char* space, glm::dvec3 (*frame)(const glm::dvec3&)) {
    std::ofstream out(file, std::ios::binary);
    out << "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 12 10 6\nspace: " << space
        << "\nspace directions: (" << vec(frame(step[0]), ",") << ") (" << vec(frame(step[1]), ",")
        << ") (" << vec(frame(step[2]), ",") << ")\nspace origin: (" << vec(frame(originLps), ",")
        << ")\nendian: little\nencoding: raw\n\n"
        << voxels;
  };
  nrrd(dir / "lps.nrrd", "left-posterior-superior", [](const glm::dvec3& p) { return p; });
  nrrd(dir / "ras.nrrd", "RAS", lpsToRas);
  {
    // NIfTI-1, sform in RAS: index (i, j, k) -> world.
    std::string h(352, '\0');
    auto put = [&](std::size_t at, auto v) { std::memcpy(h.data() + at, &v, sizeof v); };
    put(0, std::int32_t{348});
    const std::int16_t dims[8] = {3, 12, 10, 6, 1, 1, 1, 1};
    std::memcpy(h.data() + 40, dims, sizeof dims);
    put(70, std::int16_t{512});  // uint16
    put(72, std::int16_t{16});
    const float pixdim[8] = {1, 0.8f, 0.6f, 2.5f, 1, 1, 1, 1};
    std::memcpy(h.data() + 76, pixdim, sizeof pixdim);
    put(108, 352.0f);
    put(254, std::int16_t{1});  // sform_code
    for (int r = 0; r < 3; ++r) {
      const float srow[4] = {float(lpsToRas(step[0])[r]), float(lpsToRas(step[1])[r]),
                             float(lpsToRas(step[2])[r]), float(lpsToRas(originLps)[r])};
      std::memcpy(h.data() + 280 + 16 * r, srow, sizeof srow);
    }
    std::memcpy(h.data() + 344, "n+1\0", 4);
    std::ofstream(dir / "anatomy.nii", std::ios::binary) << h << voxels;
  }
  // The camera looks at the block's side of the volume, in RAS.
  const glm::dvec3 centre =
      lpsToRas(originLps + 0.5 * (step[0] * double(cols - 1) + step[1] * double(rows - 1) +
                                  step[2] * double(slices - 1)));
  const glm::dvec3 eye = centre + glm::dvec3(25.0, 30.0, 12.0);
  {
    std::ifstream in(std::string(VOXFLOW_SOURCE_DIR) + "/workspaces/default.vfw");
    std::string ws((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "ws.vfw") << ws;
  }
  std::vector<std::shared_ptr<Image>> pictures;
  for (const fs::path& file : {dir / "series" / "", dir / "anatomy.mha", dir / "lps.nrrd",
                               dir / "ras.nrrd", dir / "anatomy.nii"}) {
    const fs::path png = dir / ("picture" + std::to_string(pictures.size()) + ".png");
    const std::string command =
        std::string(VOXFLOW_PROGRAM) + " run " + (dir / "ws.vfw").string() +
        " --set source.mode=file --set source.file=" + file.string() +
        " --set 'eep.camera={lookFrom: [" + vec(eye, ",") + "], lookTo: [" + vec(centre, ",") +
        "], up: [0, 0, 1], fovY: 40, near: 1, far: 500}' --set eep.imageSize=[96,96] -q -o " +
        png.string();
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    pictures.push_back(io::readImage(png));
  }
  const auto& first = pictures.front();
  double covered = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) covered += first->pixel(x, y).a > 0.2f ? 1 : 0;
  EXPECT_GT(covered, 96 * 96 * 0.05) << "the volume is in view";
  for (std::size_t n = 1; n < pictures.size(); ++n) {
    float worst = 0;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x) {
        const glm::vec4 d = glm::abs(first->pixel(x, y) - pictures[n]->pixel(x, y));
        worst = std::max({worst, d.r, d.g, d.b, d.a});
      }
    EXPECT_LE(worst * 255.0f, 1.0f + 1e-3f) << "picture " << n << " differs from the DICOM series";
  }
}

TEST(VtkReaders, MetaImageTransformMatrixOrientsTheVolume) {
  // VTK 9.1's reader ignores TransformMatrix; voxflow applies it (axis vectors one after another,
  // as ITK writes them) with Offset as the first voxel's centre.
  vvtk::registerReaders();
  const fs::path file = tempDir("mha_oriented") / "oblique.mha";
  {
    std::ofstream out(file, std::ios::binary);
    out << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           "CompressedData = False\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 5 -3 2\n"
           "ElementSpacing = 0.5 1 2\nDimSize = 4 3 2\nElementType = MET_UCHAR\n"
           "ElementDataFile = LOCAL\n";
    for (int v = 0; v < 24; ++v) out.put(static_cast<char>(v));
  }
  auto v = io::readVolume(file);
  ASSERT_EQ(v->dimensions(), glm::ivec3(4, 3, 2));
  const glm::dvec3 axes[3] = {{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}};
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 4; ++i) {
        const glm::dvec3 t = (glm::dvec3(i, j, k) + 0.5) / glm::dvec3(4, 3, 2);
        const glm::dvec3 p = lpsToRas(glm::dvec3(v->textureToWorld() * glm::dvec4(t, 1.0)));
        const glm::dvec3 expected =
            glm::dvec3(5, -3, 2) + axes[0] * (0.5 * i) + axes[1] * (1.0 * j) + axes[2] * (2.0 * k);
        EXPECT_NEAR(glm::length(p - expected), 0.0, 1e-9) << i << " " << j << " " << k;
        EXPECT_EQ(v->voxelAsDouble(i, j, k), i + 4 * j + 12 * k);
      }
    }
  }
  // 2D, as ITK writes every 2D image: a 2 x 2 TransformMatrix, one slice as thick as its
  // smaller pixel, its normal completing the axes.
  const fs::path flat = file.parent_path() / "flat.mha";
  {
    std::ofstream out(flat, std::ios::binary);
    out << "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           "CompressedData = False\nTransformMatrix = 0 1 -1 0\nOffset = 5 -3\n"
           "ElementSpacing = 0.5 1\nDimSize = 4 3\nElementType = MET_UCHAR\n"
           "ElementDataFile = LOCAL\n";
    for (int b = 0; b < 12; ++b) out.put(static_cast<char>(b));
  }
  auto image2d = io::readVolume(flat);
  ASSERT_EQ(image2d->dimensions(), glm::ivec3(4, 3, 1));
  EXPECT_EQ(image2d->spacing(), glm::dvec3(0.5, 1.0, 0.5));
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 4; ++i) {
      const glm::dvec3 t = (glm::dvec3(i, j, 0) + 0.5) / glm::dvec3(4, 3, 1);
      const glm::dvec3 p = lpsToRas(glm::dvec3(image2d->textureToWorld() * glm::dvec4(t, 1.0)));
      const glm::dvec3 expected = glm::dvec3(5, -3, 0) + axes[0] * (0.5 * i) + axes[1] * (1.0 * j);
      EXPECT_NEAR(glm::length(p - expected), 0.0, 1e-9) << i << " " << j;
    }
  }
  // Several channels per voxel: refused, not cut to the first.
  {
    std::ofstream out(file.parent_path() / "rgb.mha", std::ios::binary);
    out << "ObjectType = Image\nNDims = 3\nElementNumberOfChannels = 3\nElementSpacing = 1 1 1\n"
           "DimSize = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nabc";
  }
  test::expectReadErrorNamingTheFile([](const fs::path& p) { io::readVolume(p); },
                                     file.parent_path() / "rgb.mha");
  // A malformed matrix is one clear error (VTK's parser already refuses this one).
  std::ofstream(file.parent_path() / "bad_matrix.mha", std::ios::binary)
      << "ObjectType = Image\nNDims = 3\nTransformMatrix = 1 0 0\nElementSpacing = 1 1 1\n"
         "DimSize = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"
      << '\0';
  test::expectReadErrorNamingTheFile([](const fs::path& f) { io::readVolume(f); },
                                     file.parent_path() / "bad_matrix.mha");
}

// The mapper's settings reach the ray caster typed (issue 16): a number arrives as the double it
// was (no text round trip), a setting of the wrong type is an error naming the property, and
// settings survive a change of ray caster and move to another HostRaycaster.
TEST(VtkHostRaycaster, SettingsAreTypedAndKept) {
  voxflow::vtk::HostRaycaster host;
  const double rate = 1.2345678901234567;
  host.setNumber("samplingRate", rate);
  host.setFlag("shading", true);
  host.setOption("volumeFilter", "nearest");
  auto caster = [&]() -> RaycasterBase& {
    return dynamic_cast<RaycasterBase&>(*host.network().find("raycaster"));
  };
  EXPECT_EQ(caster().samplingRate.get(), rate);
  EXPECT_TRUE(caster().shading.get());
  EXPECT_EQ(caster().volumeFilter.value(), VolumeFilter::Nearest);
  try {
    host.setNumber("shading", 1.0);
    ADD_FAILURE() << "a number accepted by a bool property";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().property, "shading");
  }
  EXPECT_THROW(host.setNumber("transferFunctionResolution", 2.5), Error);  // not an integer
  EXPECT_THROW(host.setOption("volumeFilter", "cubic"), Error);
  host.setRaycaster("VolumeRaycaster");
  EXPECT_EQ(caster().samplingRate.get(), rate);
  EXPECT_EQ(caster().volumeFilter.value(), VolumeFilter::Nearest);
  voxflow::vtk::HostRaycaster other;
  other.apply(host.settings());
  EXPECT_EQ(dynamic_cast<RaycasterBase&>(*other.network().find("raycaster")).samplingRate.get(),
            rate);
}
