// Transfer functions users can author (issue 17): points in data units, named colour maps
// against their published values, ParaView presets, label tables; and the guard that a function
// in data units is never evaluated before it is resolved for a volume.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/property.hpp"
#include "voxflow/core/transfer_function_authoring.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
void expectNear(const glm::dvec3& a, const glm::dvec3& b, double tolerance,
                const std::string& what) {
  EXPECT_LE(glm::length(a - b), tolerance) << what << ": (" << a.r << ", " << a.g << ", " << a.b
                                           << ") vs (" << b.r << ", " << b.g << ", " << b.b << ")";
}
}  // namespace

TEST(TransferFunctionAuthoring, DataUnitsResolveExactlyForTheVolumesRange) {
  // CT-like: transparent up to 200 HU, bone from 700; the volume spans [-1024, 3071].
  const TransferFunction data(
      {{-2000, {0, 0, 0, 0}}, {200, {1, 0.5, 0.3, 0}}, {700, {1, 1, 0.9, 0.8}}}, TFUnits::Data);
  EXPECT_THROW(data.evaluate(0.5), Error) << "never evaluated unresolved";
  EXPECT_THROW(data.opticalDepthLut(16), Error);
  const TransferFunction n = data.normalisedFor(-1024, 3071);
  EXPECT_EQ(n.units(), TFUnits::Normalised);
  auto at = [](double hu) { return (hu + 1024.0) / 4095.0; };
  EXPECT_NEAR(n.evaluate(at(200)).r, 1.0, 1e-12);
  EXPECT_NEAR(n.evaluate(at(450)).a, 0.4, 1e-12);
  EXPECT_NEAR(n.evaluate(at(3000)).a, 0.8, 1e-12);
  // Cut exactly at the range's ends: the function below -1024 is interpolated there.
  EXPECT_NEAR(n.evaluate(0.0).r, (2000.0 - 1024.0) / 2200.0, 1e-12);
  EXPECT_THROW(data.normalisedFor(5, 5), Error);
  // The YAML form: 'data' points, one unit per function.
  TransferFunctionProperty p("tf", "TF", TransferFunction{}, "help");
  p.fromYaml(YAML::Load("[{data: -1000, color: [0, 0, 0, 0]}, {data: 400, color: [1, 1, 1, 1]}]"));
  EXPECT_EQ(p.get().units(), TFUnits::Data);
  TransferFunctionProperty back("tf", "TF", TransferFunction{}, "help");
  back.fromYaml(p.toYaml());
  EXPECT_EQ(back.get(), p.get());
  EXPECT_NE(
      errorMessage([&] {
        p.fromYaml(YAML::Load("[{data: 0, color: [0, 0, 0, 0]}, {value: 1, color: [1, 1, 1, 1]}]"));
      }).find("mix"),
      std::string::npos);
}

TEST(TransferFunctionAuthoring, ColourMapsMatchTheirPublishedValues) {
  // matplotlib's tables (their first and last entries) and Moreland's cool-warm table
  // (CoolWarmFloat33: the middle and the first quarter).
  expectNear(colormapColor("viridis", 0), {0.267004, 0.004874, 0.329415}, 1e-6, "viridis 0");
  expectNear(colormapColor("viridis", 1), {0.993248, 0.906157, 0.143936}, 1e-6, "viridis 1");
  expectNear(colormapColor("magma", 1), {0.987053, 0.991438, 0.749504}, 1e-6, "magma 1");
  expectNear(colormapColor("inferno", 0), {0.001462, 0.000466, 0.013866}, 1e-6, "inferno 0");
  expectNear(colormapColor("plasma", 0), {0.050383, 0.029803, 0.527975}, 1e-6, "plasma 0");
  expectNear(colormapColor("cividis", 0), {0.0, 0.135112, 0.304751}, 1e-6, "cividis 0");
  expectNear(colormapColor("coolToWarm", 0.5), {0.865395, 0.865208, 0.865410}, 2e-3,
             "cool-warm 0.5");
  expectNear(colormapColor("coolToWarm", 0.25), {0.552953, 0.688929, 0.995376}, 5e-3,
             "cool-warm 0.25");
  expectNear(colormapColor("grayscale", 0.3), glm::dvec3(0.3), 1e-12, "grayscale");
  const std::string m = errorMessage([] { colormapColor("jet", 0.5); });
  EXPECT_NE(m.find("viridis"), std::string::npos) << m;
  // The map form: a colour map with an opacity ramp, in data units.
  TransferFunctionProperty p("tf", "TF", TransferFunction{}, "help");
  p.fromYaml(YAML::Load(
      "{colormap: viridis, range: [100, 300], opacity: [[150, 0], [300, 0.5]], units: data}"));
  ASSERT_EQ(p.get().units(), TFUnits::Data);
  const TransferFunction n = p.get().normalisedFor(0, 400);
  expectNear(glm::dvec3(n.evaluate(0.25)), colormapColor("viridis", 0), 1e-9, "range start");
  expectNear(glm::dvec3(n.evaluate(0.5)), colormapColor("viridis", 0.5), 1e-9, "range middle");
  EXPECT_NEAR(n.evaluate(0.5).a, 0.5 * (200.0 - 150.0) / 150.0, 1e-12);
  EXPECT_EQ(n.evaluate(0.3).a, 0.0);
  for (const char* bad : {"{colormap: viridis, labels: x.txt}", "{colormap: viridis, gamma: 2}",
                          "{colormap: viridis, units: data}", "{opacity: [[0, 1]]}"}) {
    EXPECT_THROW(p.fromYaml(YAML::Load(bad)), Error) << bad;
  }
}

TEST(TransferFunctionAuthoring, ParaViewPresetsReadAsParaViewDefinesThem) {
  TempDir dir;
  // ParaView's own "Cool to Warm" preset, as ParaView exports it: Diverging between two colours.
  writeFile(
      dir / "cw.json",
      "[{\"ColorSpace\": \"Diverging\", \"Name\": \"Cool to Warm\", \"RGBPoints\": [-5, "
      "0.23137254902, 0.298039215686, 0.752941176471, 15, 0.705882352941, 0.0156862745098, "
      "0.149019607843]}, {\"Name\": \"Steps\", \"ColorSpace\": \"RGB\", \"RGBPoints\": [0, 1, "
      "0, 0, 2, 0, 1, 0, 4, 0, 0, 1], \"Points\": [0, 0, 0.5, 0, 4, 1, 0.5, 0]}]");
  const ColorPoints cw = readParaViewPreset(dir / "cw.json", "");
  for (const double t : {0.1, 0.37, 0.5, 0.8}) {
    // The sampled points, linearly between: close to the exact diverging colour.
    std::size_t k = 0;
    while (cw.x[k + 1] < t) ++k;
    const double w = (t - cw.x[k]) / (cw.x[k + 1] - cw.x[k]);
    expectNear(glm::mix(cw.rgb[k], cw.rgb[k + 1], w), colormapColor("coolToWarm", t), 2e-3,
               "preset at " + std::to_string(t));
  }
  TransferFunctionProperty p("tf", "TF", TransferFunction{}, "help");
  p.fromYaml(YAML::Load("{preset: cw.json, presetName: Steps}"),
             SerializationContext{dir.path(), "w.vfw"});
  const TransferFunction steps = p.get();
  expectNear(glm::dvec3(steps.evaluate(0.5)), {0, 1, 0}, 1e-12, "the middle RGB point");
  EXPECT_NEAR(steps.evaluate(0.75).a, 0.75, 1e-12) << "the preset's opacity points";
  const std::string m = errorMessage([&] {
    p.fromYaml(YAML::Load("{preset: cw.json, presetName: Jet}"),
               SerializationContext{dir.path(), "w.vfw"});
  });
  EXPECT_NE(m.find("'Steps'"), std::string::npos) << m;
  writeFile(dir / "bad.json", "{\"Name\": \"x\", \"RGBPoints\": [0, 1, 2]}");
  EXPECT_THROW(readParaViewPreset(dir / "bad.json", ""), Error);
}

TEST(TransferFunctionAuthoring, LabelTablesGiveEachLabelItsColour) {
  TempDir dir;
  writeFile(dir / "FreeSurferColorLUT.txt",
            "#No. Label Name:                R   G   B   A\n"
            "0   Unknown                      0   0   0   0\n"
            "2   Left-Cerebral-White-Matter 245 245 245   0\n"
            "3   Left-Cerebral-Cortex       205  62  78  127\n"
            "7   Left-Cerebellum-White      220 248 164   0\n");
  writeFile(dir / "snap.txt",
            "# ITK-SNAP Label Description File\n"
            "    0     0    0    0        0  0  0    \"Clear Label\"\n"
            "    1   255    0    0        1  1  1    \"Label 1\"\n"
            "    2     0  255    0      0.5  1  1    \"Label 2\"\n"
            "    3     0    0  255        1  0  1    \"Hidden\"\n");
  const TransferFunction fs = readLabelTable(dir / "FreeSurferColorLUT.txt").normalisedFor(0, 10);
  auto at = [](const TransferFunction& tf, double label) { return tf.evaluate(label / 10.0); };
  EXPECT_EQ(at(fs, 0).a, 0.0) << "the background";
  expectNear(glm::dvec3(at(fs, 2)), glm::dvec3(245.0 / 255.0), 1e-12, "label 2");
  EXPECT_NEAR(at(fs, 3).a, 1.0 - 127.0 / 255.0, 1e-12);
  EXPECT_EQ(at(fs, 5).a, 0.0) << "an unlisted label";
  EXPECT_NEAR(at(fs, 7).a, 1.0, 1e-12);
  const TransferFunction snap = readLabelTable(dir / "snap.txt").normalisedFor(0, 10);
  expectNear(glm::dvec3(at(snap, 1)), {1, 0, 0}, 1e-12, "ITK-SNAP label 1");
  EXPECT_NEAR(at(snap, 2).a, 0.5, 1e-12);
  EXPECT_EQ(at(snap, 3).a, 0.0) << "not visible";
  writeFile(dir / "twice.txt", "1 a 1 2 3 0\n1 b 4 5 6 0\n");
  EXPECT_NE(errorMessage([&] { readLabelTable(dir / "twice.txt"); }).find("twice"),
            std::string::npos);
  writeFile(dir / "broken.txt", "1 a 1 2 3 0\nnonsense here\n");
  EXPECT_NE(errorMessage([&] { readLabelTable(dir / "broken.txt"); }).find("broken.txt:2"),
            std::string::npos);
}

// Through a workspace with empty-space skipping: a function in data units renders exactly as
// its normalised equivalent (the ESS generator and the ray caster resolve it alike).
TEST(TransferFunctionAuthoring, DataUnitsRenderAsTheirNormalisedEquivalent) {
  TempDir dir;
  const std::string ws = (sourceDir() / "workspaces/strands_octree.vfw").string();
  auto render = [&](const std::string& tf, const std::string& png) {
    const auto r = runCli({"run", ws, "--set", "source.dimensions=[48,48,48]", "--set",
                           "source.overrideValueRange=true", "--set", "source.valueRange=[0, 255]",
                           "--set", "raycaster.transferFunction=" + tf, "--set",
                           "eep.imageSize=[64,64]", "-q", "-o", (dir / png).string()});
    EXPECT_EQ(r.code, 0) << r.err;
    return readFile(dir / png);
  };
  const std::string data = render(
      "[{data: 25.5, color: [0, 0, 0, 0]}, {data: 127.5, color: [1, 0.6, 0.2, 0.9]}]", "data.png");
  const std::string normalised = render(
      "[{value: 0.1, color: [0, 0, 0, 0]}, {value: 0.5, color: [1, 0.6, 0.2, 0.9]}]", "norm.png");
  EXPECT_FALSE(data.empty());
  EXPECT_EQ(data, normalised);
}
