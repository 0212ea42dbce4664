// LookingGlassSwizzler on the GPU against a CPU implementation of the interleaving formulas
// (docs/lookingglass.md): a view-coded quilt (each tile filled with its view index + 1) is
// swizzled and every sub-pixel decoded. A view may differ by one only where t * N lies within
// 1e-3 of an integer (float32 on the GPU, double here).
#include <cmath>
#include <filesystem>

#include "gl/gl_test_util.hpp"
#include "lookingglass/looking_glass_swizzler.hpp"
#include "lookingglass/quilt_source.hpp"
#include "output/image_export.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/view_layout.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace lg = voxflow::lookingglass;

namespace {

// cols x rows tiles of `tile` pixels (plus `pad` pixels of padding right and top), tile n
// holding n + 1 in every channel.
std::shared_ptr<Image> viewCodedQuilt(glm::ivec2 tiles, glm::ivec2 tile, glm::ivec2 pad = {}) {
  const glm::ivec2 size = tiles * tile + pad;
  auto img = std::make_shared<Image>(size, PixelFormat::RGBA32F);
  std::vector<float> px(static_cast<std::size_t>(size.x) * size.y * 4, -1.0f);
  for (int y = 0; y < tiles.y * tile.y; ++y) {
    for (int x = 0; x < tiles.x * tile.x; ++x) {
      const int n = (y / tile.y) * tiles.x + x / tile.x;
      for (int c = 0; c < 4; ++c) {
        px[(static_cast<std::size_t>(y) * size.x + x) * 4 + c] = static_cast<float>(n + 1);
      }
    }
  }
  img->setColor(std::move(px));
  auto layout = std::make_shared<ViewLayout>();
  layout->tiles = tiles;
  layout->tileSize = tile;
  img->setViewLayout(layout);
  return img;
}

struct Rig {
  Network net;
  LookingGlassSwizzler* swizzler;
  KeepImage* keep;
  explicit Rig(std::shared_ptr<Image> quilt) {
    net.add("quilt", std::make_unique<FixedImage>(std::move(quilt)));
    swizzler = static_cast<LookingGlassSwizzler*>(
        &net.add("swizzler", std::make_unique<LookingGlassSwizzler>()));
    keep = static_cast<KeepImage*>(&net.add("keep", std::make_unique<KeepImage>()));
    net.connect("quilt.image", "swizzler.quilt");
    net.connect("swizzler.panel", "keep.image");
    swizzler->outputFormat.set("rgba32f");
    swizzler->sampling.set("nearest");
  }
  const Image& swizzle(EvaluationContext& ctx) {
    Evaluator(net).evaluate(ctx);
    return *keep->image;
  }
};

// The expected view fraction t of channel c at pixel (px, py) (py from the bottom).
double expectedFraction(const lg::Calibration& cal, int px, int py, int c) {
  const lg::DerivedUniforms u = lg::deriveUniforms(cal);
  const double w = cal.screenW, h = cal.screenH;
  const double x = (px + 0.5) / w, y = (py + 0.5) / h;
  double a;
  if (cal.usesSubpixelCells()) {
    const int cells = static_cast<int>(cal.subpixelCells.size());
    int cell = 0;
    switch (cal.cellPatternMode) {
      case 1:
        cell = (px + py) % 2;
        break;
      case 2:
        cell = px % 2;
        break;
      case 3:
        cell = (py + 2 * (px % 2)) % 4;
        break;
      case 4:
        cell = py % 2;
        break;
      default:
        break;
    }
    const auto& s = cal.subpixelCells[static_cast<std::size_t>(cell % cells)];
    const glm::dvec2 o = c == 0 ? s.red : (c == 1 ? s.green : s.blue);
    a = ((x + o.x / w) + (y + o.y / h) * u.tiltU) * u.pitchU - u.centerU;
  } else {
    const int k = c == 0 ? u.ri : (c == 1 ? 1 : u.bi);
    a = (x + k * u.subp + y * u.tiltU) * u.pitchU - u.centerU;
  }
  const double p = a - std::floor(a);
  return cal.invView ? 1.0 - p : p;
}

struct Decoded {
  std::size_t checked = 0, nearBoundary = 0;
  std::vector<std::size_t> perView;
};

// Checks every `step`-th pixel's three sub-pixels against the formulas.
Decoded checkAgainstFormulas(const Image& panel, const lg::Calibration& cal, int views, int step) {
  Decoded d;
  d.perView.assign(static_cast<std::size_t>(views), 0);
  const auto& px = panel.color();
  for (int y = 0; y < cal.screenH; y += step) {
    for (int x = 0; x < cal.screenW; x += step) {
      for (int c = 0; c < 3; ++c) {
        const double tn = expectedFraction(cal, x, y, c) * views;
        const int expected = std::min(static_cast<int>(std::floor(tn)), views - 1);
        const float v = px[(static_cast<std::size_t>(y) * cal.screenW + x) * 4 + c];
        const int got = static_cast<int>(std::lround(v)) - 1;
        ++d.checked;
        if (got >= 0 && got < views) ++d.perView[static_cast<std::size_t>(got)];
        if (got == expected) continue;
        const bool near = std::abs(tn - std::round(tn)) < 1e-3;
        const int diff = std::abs(got - expected);
        d.nearBoundary += near;
        EXPECT_TRUE(near && (diff == 1 || diff == views - 1))
            << "pixel " << x << "," << y << " channel " << c << ": view " << got << ", expected "
            << expected << " (t*N = " << tn << ")";
        if (::testing::Test::HasFailure()) return d;
      }
    }
  }
  return d;
}

}  // namespace

class LookingGlassSwizzlerTest : public BackendTest {};

TEST_P(LookingGlassSwizzlerTest, PortraitSubPixelsShowTheViewsTheFormulasGive) {
  Rig rig(viewCodedQuilt({8, 6}, {21, 28}));
  const lg::Calibration cal = lg::devicePreset("portrait").calibration;
  const Image& panel = rig.swizzle(*ctx_);
  ASSERT_EQ(panel.size(), glm::ivec2(1536, 2048));
  const Decoded d = checkAgainstFormulas(panel, cal, 48, 1);
  // Every view appears.
  for (int v = 0; v < 48; ++v) EXPECT_GT(d.perView[static_cast<std::size_t>(v)], 0u) << v;
  // The worked example's pixel (0, 0): views 3, 1, 46.
  const glm::vec4 p0 = panel.pixel(0, 0);
  EXPECT_EQ(glm::ivec3(glm::round(glm::vec3(p0))) - 1, glm::ivec3(3, 1, 46));
  std::cout << d.checked << " sub-pixels checked, " << d.nearBoundary
            << " a view off where t*N is within 1e-3 of an integer\n";
}

TEST_P(LookingGlassSwizzlerTest, InvViewMapsViewVToNMinus1MinusV) {
  Rig rig(viewCodedQuilt({8, 6}, {21, 28}));
  rig.swizzler->invView.set("on");
  const std::vector<float> on = rig.swizzle(*ctx_).color();
  rig.swizzler->invView.set("off");
  const Image& offImage = rig.swizzle(*ctx_);
  const std::vector<float>& off = offImage.color();
  lg::Calibration cal = lg::devicePreset("portrait").calibration;
  cal.invView = false;
  checkAgainstFormulas(offImage, cal, 48, 3);
  std::size_t agree = 0, total = 0;
  for (std::size_t i = 0; i < on.size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      const int a = static_cast<int>(std::lround(on[i + c])) - 1;
      const int b = static_cast<int>(std::lround(off[i + c])) - 1;
      agree += a == 47 - b;
      ++total;
    }
  }
  // Only sub-pixels right on a view boundary (where floor((1 - p) N) != N - 1 - floor(p N))
  // may differ.
  EXPECT_GT(static_cast<double>(agree) / static_cast<double>(total), 0.995);
}

TEST_P(LookingGlassSwizzlerTest, Gen3PanelsUseTheirSubPixelCells) {
  const lg::DevicePreset& p = lg::devicePreset("16-gen3");
  ASSERT_TRUE(p.calibration.usesSubpixelCells());
  Rig rig(viewCodedQuilt({7, 7}, {32, 18}));
  rig.swizzler->device.set("16-gen3");
  const Image& panel = rig.swizzle(*ctx_);
  ASSERT_EQ(panel.size(), glm::ivec2(3840, 2160));
  const Decoded d = checkAgainstFormulas(panel, p.calibration, 49, 3);
  for (int v = 0; v < 49; ++v) EXPECT_GT(d.perView[static_cast<std::size_t>(v)], 0u) << v;
}

TEST_P(LookingGlassSwizzlerTest, OtherQuiltAspectsAreFittedAndViewsCanBeBlended) {
  // Square views on the 0.75 Portrait: fitted to the full width, black above and below.
  Rig rig(viewCodedQuilt({8, 6}, {24, 24}));
  const Image& panel = rig.swizzle(*ctx_);
  EXPECT_EQ(panel.pixel(768, 100), glm::vec4(0, 0, 0, 1));   // v < 0.125: outside
  EXPECT_EQ(panel.pixel(768, 2000), glm::vec4(0, 0, 0, 1));  // v > 0.875: outside
  EXPECT_GE(panel.pixel(768, 1024).r, 1.0f);                 // inside: a view
  // Blending: each channel lies between its two neighbouring views (codes v + 1 and v + 2).
  rig.swizzler->quiltAspect.set(0.75);
  rig.swizzler->views.set("blend");
  const Image& blended = rig.swizzle(*ctx_);
  const lg::Calibration cal = lg::devicePreset("portrait").calibration;
  int fractional = 0;
  for (int x = 0; x < 1536; x += 37) {
    const int y = 1000;
    const glm::vec4 b = blended.pixel(x, y);
    for (int c = 0; c < 3; ++c) {
      const double tn = expectedFraction(cal, x, y, c) * 48;
      const double v0 = std::min(std::floor(tn), 47.0);
      const double expected = v0 + 1 + (v0 < 47 ? tn - std::floor(tn) : 0.0);
      EXPECT_NEAR(b[c], expected, 2e-3) << x << " " << c;
      fractional += std::abs(b[c] - std::round(b[c])) > 0.01f;
    }
  }
  EXPECT_GT(fractional, 0);
}

TEST_P(LookingGlassSwizzlerTest, QuiltsRoundTripThroughTheirFileNames) {
  // A folder of its own: the two backends' runs of this test may run at the same time.
  const TempDir tmp;
  const auto& dir = tmp.path();
  // A padded quilt (3 extra pixels right and top) written with its _qs name...
  auto quilt = viewCodedQuilt({8, 6}, {21, 28}, {3, 3});
  Network net;
  net.add("quilt", std::make_unique<FixedImage>(quilt));
  auto& ex = static_cast<ImageExport&>(net.add("export", std::make_unique<ImageExport>()));
  net.connect("quilt.image", "export.image");
  ex.file.set((dir / "codes.exr").string());
  Evaluator(net).evaluate(*ctx_);
  EXPECT_EQ(ex.writtenFile().filename(), "codes_qs8x6a0.75.exr");
  // ... read back by QuiltSource gives the same tiles and the same panel image.
  Network back;
  auto& src = static_cast<QuiltSource&>(back.add("quilt", std::make_unique<QuiltSource>()));
  src.file.set(ex.writtenFile().string());
  auto& sw = static_cast<LookingGlassSwizzler&>(
      back.add("swizzler", std::make_unique<LookingGlassSwizzler>()));
  auto& keep = static_cast<KeepImage&>(back.add("keep", std::make_unique<KeepImage>()));
  back.connect("quilt.quilt", "swizzler.quilt");
  back.connect("swizzler.panel", "keep.image");
  sw.outputFormat.set("rgba32f");
  sw.sampling.set("nearest");
  Evaluator(back).evaluate(*ctx_);
  Rig direct(quilt);
  EXPECT_EQ(keep.image->color(), direct.swizzle(*ctx_).color());
  // A name without _qs needs 'tiles'; an image without tiles is refused by the swizzler.
  std::filesystem::copy_file(ex.writtenFile(), dir / "plain.exr",
                             std::filesystem::copy_options::overwrite_existing);
  src.file.set((dir / "plain.exr").string());
  EXPECT_THROW(Evaluator(back).evaluate(*ctx_), Error);
  src.tiles.set({8, 6});
  EXPECT_NO_THROW(Evaluator(back).evaluate(*ctx_));
  auto bare = std::make_shared<Image>(glm::ivec2(16, 16), PixelFormat::RGBA32F);
  bare->setColor(std::vector<float>(16 * 16 * 4, 0.5f));
  Rig none(bare);
  try {
    none.swizzle(*ctx_);
    ADD_FAILURE() << "an image without tiles was swizzled";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("QuiltSource"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// A quilt given in code (Python's voxflow.swizzle, QuiltSource::provide) swizzles as the same
// quilt read from a file; it needs 'tiles', and not a file as well.
TEST_P(LookingGlassSwizzlerTest, AQuiltGivenInCodeSwizzlesAsTheQuiltItIs) {
  auto quilt = viewCodedQuilt({8, 6}, {21, 28}, {3, 3});
  Network net;
  auto& src = static_cast<QuiltSource&>(net.add("quilt", std::make_unique<QuiltSource>()));
  auto& sw = static_cast<LookingGlassSwizzler&>(
      net.add("swizzler", std::make_unique<LookingGlassSwizzler>()));
  auto& keep = static_cast<KeepImage&>(net.add("keep", std::make_unique<KeepImage>()));
  net.connect("quilt.quilt", "swizzler.quilt");
  net.connect("swizzler.panel", "keep.image");
  sw.outputFormat.set("rgba32f");
  sw.sampling.set("nearest");
  auto given = std::make_shared<Image>(quilt->size(), PixelFormat::RGBA32F);
  given->setColor(quilt->color());  // no layout: the tiles come from 'tiles'
  src.provide(given);
  EXPECT_THROW(Evaluator(net).evaluate(*ctx_), Error);  // no tiles
  src.tiles.set({8, 6});
  Evaluator(net).evaluate(*ctx_);
  Rig direct(quilt);
  EXPECT_EQ(keep.image->color(), direct.swizzle(*ctx_).color());
  EXPECT_FALSE(given->viewLayout());  // the layout went on a copy
  src.file.set("also_a_file_qs8x6a0.75.png");
  EXPECT_THROW(Evaluator(net).evaluate(*ctx_), Error);
}

// Every device preset: the quilt MultiViewEntryExitPoints renders for it, swizzled onto the full
// panel, covers every pixel (a view rendered at the tile's aspect instead of the panel's left
// 43.8% of the 16" gen3 black); its file name carries the views' aspect, as the preset says; and
// the same quilt read back by QuiltSource (its name's a{aspect}) covers the panel too.
TEST(LookingGlassPresets, EveryPresetsQuiltCoversItsWholePanel) {
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  const TempDir dir;
  for (const lg::DevicePreset& preset : lg::devicePresets()) {
    SCOPED_TRACE(preset.id);
    Network views;
    views.add("source", std::make_unique<FixedVolume>(constantVolume({8, 8, 8}, 0.5f)));
    auto& eep = static_cast<MultiViewEntryExitPoints&>(
        views.add("eep", std::make_unique<MultiViewEntryExitPoints>()));
    auto& keep = static_cast<KeepEntryExit&>(views.add("keep", std::make_unique<KeepEntryExit>()));
    views.connect("source.volume", "eep.volume");
    views.connect("eep.entry", "keep.entry");
    views.connect("eep.exit", "keep.exit");
    eep.device.set(preset.id);
    eep.quiltScale.set(0.05);
    Evaluator(views).evaluate(*ctx);
    const auto layout = keep.entryImage->viewLayout();
    ASSERT_TRUE(layout);
    EXPECT_EQ(layout->tiles, glm::ivec2(preset.quilt.cols, preset.quilt.rows));
    EXPECT_DOUBLE_EQ(layout->aspect(), preset.quilt.aspect);
    // A white quilt with that layout, written with its name and swizzled.
    auto quilt = std::make_shared<Image>(keep.entryImage->size(), PixelFormat::RGBA32F);
    quilt->setColor(std::vector<float>(quilt->pixelCount() * 4, 1.0f));
    quilt->setViewLayout(layout);
    Network out;
    out.add("quilt", std::make_unique<FixedImage>(quilt));
    auto& ex = static_cast<ImageExport&>(out.add("export", std::make_unique<ImageExport>()));
    out.connect("quilt.image", "export.image");
    ex.file.set((dir / (preset.id + ".png")).string());
    Evaluator(out).evaluate(*ctx);
    EXPECT_EQ(ex.writtenFile().filename().string(),
              preset.id +
                  lg::quiltSuffix(preset.quilt.cols, preset.quilt.rows, preset.quilt.aspect) +
                  ".png");
    // The chain end to end: MultiViewEntryExitPoints' layout -> the exported name ->
    // QuiltSource -> the full panel.
    Network net;
    auto& src = static_cast<QuiltSource&>(net.add("quilt", std::make_unique<QuiltSource>()));
    auto& sw = static_cast<LookingGlassSwizzler&>(
        net.add("swizzler", std::make_unique<LookingGlassSwizzler>()));
    auto& panel = static_cast<KeepImage&>(net.add("keep", std::make_unique<KeepImage>()));
    net.connect("quilt.quilt", "swizzler.quilt");
    net.connect("swizzler.panel", "keep.image");
    src.file.set(ex.writtenFile().string());
    sw.device.set(preset.id);
    Evaluator(net).evaluate(*ctx);
    ASSERT_EQ(panel.image->size(),
              glm::ivec2(preset.calibration.screenW, preset.calibration.screenH));
    const auto& px = panel.image->color();
    std::size_t black = 0;
    for (std::size_t p = 0; p < px.size(); p += 4) black += px[p] + px[p + 1] + px[p + 2] == 0;
    EXPECT_EQ(black, 0u);
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(LookingGlassSwizzlerTest);
