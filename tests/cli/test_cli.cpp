// The command line as a user meets it: successful runs, and every kind of bad input ending
// in one clear message, a non-zero exit, no crash and no partial output file.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>

#include <yaml-cpp/yaml.h>

#include "test_util.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

struct BadInput {
  const char* name;
  std::string workspace;                 // full workspace text
  std::vector<std::string> mustMention;  // substrings of the message
  int exitCode;
  std::vector<std::pair<std::string, std::string>> files = {};  // extra files to write
};

std::string withProps(const std::string& ws, const std::string& anchor, const std::string& add) {
  std::string s = ws;
  const auto pos = s.find(anchor);
  EXPECT_NE(pos, std::string::npos) << anchor;
  s.insert(pos + anchor.size(), add);
  return s;
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  s.replace(pos, from.size(), to);
  return s;
}

}  // namespace

TEST(Cli, RunWritesTheImageAndPrintsTimes) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("render.png"));
  const auto r = runCli({"run", (dir / "w.vfw").string(), "-o", (dir / "out.png").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "out.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "render.png"));  // -o replaced it
  for (const char* s : {"raycaster", "VolumeRaycaster", "wall ms", "gpu ms", "total", "GL: "}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
}

TEST(Cli, SetOverridesAndBackendChoice) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("render.png"));
  const auto r = runCli({"run", (dir / "w.vfw").string(), "--gl", "osmesa", "--set",
                         "raycaster.samplingRate=4", "--set", "eep.imageSize=[20, 10]", "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_TRUE(std::filesystem::exists(dir / "render.png"));
  const auto bad = runCli({"run", (dir / "w.vfw").string(), "--set", "raycaster.samplingRate=0"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("processor 'raycaster', property 'samplingRate'"), std::string::npos)
      << bad.err;
  EXPECT_EQ(runCli({"run", (dir / "w.vfw").string(), "--gl", "vulkan"}).code, 2);
}

TEST(Cli, ValidateDescribeAndHelp) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("render.png"));
  auto r = runCli({"validate", (dir / "w.vfw").string()});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("a run executes: source eep raycaster export"), std::string::npos) << r.out;
  r = runCli({"describe"});
  EXPECT_EQ(r.code, 0);
  for (const char* t : {"VolumeSource", "EntryExitPoints", "VolumeRaycaster", "ImageExport",
                        "samplingRate : float = 2  [0.001, 1000]"}) {
    EXPECT_NE(r.out.find(t), std::string::npos) << t;
  }
  EXPECT_EQ(runCli({"describe", "Nope"}).code, 1);
  for (const char* cmd : {"run", "describe", "validate", "save"}) {
    r = runCli({cmd, "--help"});
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find(std::string("usage: voxflow ") + cmd), std::string::npos);
  }
  EXPECT_EQ(runCli({}).code, 2);
  EXPECT_EQ(runCli({"frobnicate"}).code, 2);
  EXPECT_EQ(runCli({"run"}).code, 2);
  EXPECT_EQ(runCli({"run", "a.vfw", "--bogus"}).code, 2);
  EXPECT_EQ(runCli({"--version"}).code, 0);
}

TEST(Cli, SaveWritesTheCanonicalWorkspace) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("render.png"));
  auto r = runCli({"save", (dir / "w.vfw").string(), "--set", "raycaster.samplingRate=3.5", "-o",
                   (dir / "saved.vfw").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string saved = readFile(dir / "saved.vfw");
  EXPECT_NE(saved.find("samplingRate: 3.5"), std::string::npos) << saved;
  EXPECT_NE(saved.find("file: render.png"), std::string::npos) << saved;
  EXPECT_EQ(runCli({"validate", (dir / "saved.vfw").string()}).code, 0);
  EXPECT_EQ(runCli({"save", (dir / "w.vfw").string()}).code, 2);  // no -o
  EXPECT_EQ(runCli({"save", "--help"}).code, 0);
}

TEST(Cli, DescribeWritesMarkdownPages) {
  TempDir dir;
  const auto r = runCli({"describe", "--markdown-dir", dir.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "volume_raycaster.md"));
  EXPECT_NE(readFile(dir / "README.md").find("[VolumeSource](volume_source.md)"),
            std::string::npos);
}

TEST(Cli, SnakeCaseNamesMatchTheFiles) {
  EXPECT_EQ(cli::snakeCase("VolumeRaycaster"), "volume_raycaster");
  EXPECT_EQ(cli::snakeCase("ESSInfoGenerator"), "ess_info_generator");
  EXPECT_EQ(cli::snakeCase("BvhRaycaster"), "bvh_raycaster");
}

TEST(Cli, ProcessorDocsAreUpToDateWithTheRegistry) {
  // docs/processors/ is generated (make docs): the program (whose registry holds the shipped
  // processors only, not this binary's test processors) writes every page and the index afresh,
  // and each must equal the committed one, with no committed page left over. A stale page fails.
  TempDir dir;
  const std::string command = "'" + std::string(VOXFLOW_PROGRAM) + "' describe --markdown-dir '" +
                              dir.path().string() + "' > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const auto committed = sourceDir() / "docs" / "processors";
  int pages = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    const auto name = entry.path().filename();
    EXPECT_EQ(readFile(committed / name), readFile(entry.path()))
        << (committed / name) << " is stale: run make docs";
    ++pages;
  }
  for (const auto& entry : std::filesystem::directory_iterator(committed)) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / entry.path().filename()))
        << entry.path() << " documents no registered processor";
  }
  EXPECT_GE(pages, 14);  // 13 processors and the index
}

class CliBadInput : public ::testing::TestWithParam<int> {};

namespace {
std::vector<BadInput> badInputs() {
  const std::string ws = smallWorkspace("out.png");
  std::vector<BadInput> v;
  v.push_back({"unknown processor type",
               replaced(ws, "type: VolumeRaycaster", "type: VolumeRaycastr"),
               {"w.vfw:13", "processor 'raycaster'", "unknown processor type 'VolumeRaycastr'"},
               1});
  v.push_back({"unknown property",
               withProps(ws, "      generator: blob\n", "      generatr: noise\n"),
               {"w.vfw:7", "processor 'source'", "property 'generatr'", "unknown property"},
               1});
  v.push_back(
      {"wrong value type",
       replaced(ws, "dimensions: [24, 24, 24]", "dimensions: big"),
       {"w.vfw:7", "processor 'source'", "property 'dimensions'", "expected a list of 3 integers"},
       1});
  v.push_back({"value out of range",
               replaced(ws, "imageSize: [48, 48]", "imageSize: [48, 0]"),
               {"w.vfw:11", "processor 'eep'", "property 'imageSize'", "out of range"},
               1});
  v.push_back({"option not offered",
               replaced(ws, "generator: blob", "generator: cube"),
               {"w.vfw:6", "processor 'source'", "property 'generator'", "'cube' is not an option"},
               1});
  v.push_back({"connection to a missing port",
               replaced(ws, "eep.entry -> raycaster.entry", "eep.entri -> raycaster.entry"),
               {"w.vfw:21", "processor 'eep'", "no outport 'entri'"},
               1});
  v.push_back({"mismatched port types",
               replaced(ws, "eep.entry -> raycaster.entry", "eep.entry -> raycaster.volume"),
               {"w.vfw:21", "(Image)", "(Volume)", "port types differ"},
               1});
  v.push_back(
      {"a cycle",
       replaced(ws, "  - eep.exit -> raycaster.exit\n", "  - raycaster.image -> raycaster.exit\n"),
       {"w.vfw:22", "'raycaster.image' to 'raycaster.exit' would create a cycle"},
       1});
  v.push_back({"missing data file",
               replaced(ws, "      generator: blob\n", "      mode: file\n      file: gone.nrrd\n"),
               {"w.vfw:7", "processor 'source'", "property 'file'", "gone.nrrd", "not found"},
               1});
  v.push_back({"raw shorter than the header",
               replaced(ws, "      generator: blob\n", "      mode: file\n      file: v.dat\n"),
               {"w.vfw:7", "processor 'source'", "property 'file'",
                "'v.raw' holds 10 bytes but the header says 4 x 4 x 4"},
               1,
               {{"v.dat", "RawFile: v.raw\nResolution: 4 4 4\nFormat: UCHAR\n"},
                {"v.raw", std::string(10, 'x')}}});
  v.push_back(
      {"dimensions overflow",
       replaced(ws, "      generator: blob\n", "      mode: file\n      file: v.dat\n"),
       {"w.vfw:7", "property 'file'", "v.dat:2", "overflow"},
       1,
       {{"v.dat", "RawFile: v.raw\nResolution: 3000000000 3000000000 3000000000\nFormat: FLOAT\n"},
        {"v.raw", "x"}}});
  v.push_back({"zero dimensions",
               replaced(ws, "dimensions: [24, 24, 24]", "dimensions: [24, 0, 24]"),
               {"w.vfw:7", "property 'dimensions'", "out of range"},
               1});
  v.push_back(
      {"negative dimensions in a file",
       replaced(ws, "      generator: blob\n", "      mode: file\n      file: v.nrrd\n"),
       {"w.vfw:7", "property 'file'", "v.nrrd:4", "must be positive"},
       1,
       {{"v.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 -4 4\nencoding: raw\n\n"}}});
  v.push_back({"zero spacing",
               replaced(ws, "      generator: blob\n", "      mode: file\n      file: v.dat\n"),
               {"w.vfw:7", "property 'file'", "v.dat:4", "spacing must be positive"},
               1,
               {{"v.dat", "RawFile: v.raw\nResolution: 2 2 2\nFormat: UCHAR\nSpacing: 1 0 1\n"},
                {"v.raw", std::string(8, 'x')}}});
  v.push_back(
      {"negative spacing",
       replaced(ws, "      generator: blob\n", "      mode: file\n      file: v.nrrd\n"),
       {"w.vfw:7", "property 'file'", "spacing must be positive"},
       1,
       {{"v.nrrd",
         "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 -2\nencoding: raw\n\n" +
             std::string(8, 'x')}}});
  v.push_back({"unwritable output path",
               replaced(ws, "file: out.png", "file: no/such/folder/out.png"),
               {"w.vfw:17", "processor 'export'", "property 'file'", "does not exist"},
               4});
  v.push_back({"cannot parse", ws + "  - [\n", {"w.vfw:", "not valid YAML"}, 1});
  return v;
}
}  // namespace

TEST_P(CliBadInput, OneClearMessageNonZeroExitNoPartialOutput) {
  const BadInput b = badInputs()[static_cast<std::size_t>(GetParam())];
  TempDir dir;
  writeFile(dir / "w.vfw", b.workspace);
  for (const auto& [name, text] : b.files) writeFile(dir / name, text);
  // What a run rejects, validate and info reject with the same message (they read the input
  // files through the same code).
  for (const char* cmd : {"run", "validate", "info"}) {
    const auto r = runCli({cmd, (dir / "w.vfw").string()});
    EXPECT_EQ(r.code, b.exitCode) << b.name << " (" << cmd << "): " << r.err;
    for (const auto& s : b.mustMention) {
      EXPECT_NE(r.err.find(s), std::string::npos)
          << b.name << " (" << cmd << "): '" << s << "' missing from:\n"
          << r.err;
    }
    // One message: a single "error:" line.
    EXPECT_EQ(r.err.find("error:"), r.err.rfind("error:")) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.png")) << b.name;
    EXPECT_TRUE(filesContaining(dir.path(), ".tmp").empty()) << b.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, CliBadInput,
                         ::testing::Range(0, static_cast<int>(badInputs().size())),
                         [](const ::testing::TestParamInfo<int>& p) {
                           std::string n = badInputs()[static_cast<std::size_t>(p.param)].name;
                           for (char& c : n)
                             c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

TEST(CliNoBackend, ExitsWithCode3AndNamesBothBackends) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png"));
  setenv("VOXFLOW_EGL_LIBRARY", "/nonexistent/libEGL.so.1", 1);
  setenv("VOXFLOW_OSMESA_LIBRARY", "/nonexistent/libOSMesa.so.8", 1);
  const auto r = runCli({"run", (dir / "w.vfw").string()});
  unsetenv("VOXFLOW_EGL_LIBRARY");
  unsetenv("VOXFLOW_OSMESA_LIBRARY");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("processor 'eep'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no OpenGL 4.5 backend is available"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("EGL: cannot load"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("OSMesa: cannot load"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.png"));
}

TEST(Cli, RunFramesWritesNumberedOutputs) {
  TempDir dir;
  const std::string ws = R"(voxflow: 1
processors:
  source:
    type: VolumeSequenceSource
    properties:
      frameCount: 4
      dimensions: [16, 16, 16]
  eep:
    type: EntryExitPoints
    properties:
      imageSize: [24, 24]
  raycaster:
    type: VolumeRaycaster
  export:
    type: ImageExport
    properties:
      file: seq.png
connections:
  - source.volume -> eep.volume
  - source.volume -> raycaster.volume
  - eep.entry -> raycaster.entry
  - eep.exit -> raycaster.exit
  - raycaster.image -> export.image
)";
  writeFile(dir / "w.vfw", ws);
  const auto r = runCli({"run", (dir / "w.vfw").string(), "--frames", "1:3", "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"seq_0001.png", "seq_0002.png", "seq_0003.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "seq_0000.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "seq.png"));
  // Bad ranges are usage errors; a frame past the end names the source.
  EXPECT_EQ(runCli({"run", (dir / "w.vfw").string(), "--frames", "3"}).code, 2);
  EXPECT_EQ(runCli({"run", (dir / "w.vfw").string(), "--frames", "2:1"}).code, 2);
  const auto past = runCli({"run", (dir / "w.vfw").string(), "--frames", "0:4", "-q"});
  EXPECT_NE(past.code, 0);
  EXPECT_NE(past.err.find("has 4 frames"), std::string::npos) << past.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "seq_0000.png"));  // checked before rendering
}

// `voxflow info` says what was read: format and reader, voxels, the geometry in voxflow's world
// (here an LPS NRRD converted to RAS), values; as text and as JSON; for a workspace, every
// source and each ESS generator's active bricks.
TEST(Cli, InfoDescribesFilesAndWorkspaces) {
  TempDir dir;
  writeFile(dir / "v.nrrd",
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nspace: LPS\n"
            "space directions: (2,0,0) (0,3,0) (0,0,4)\nspace origin: (10,20,30)\n"
            "endian: little\nencoding: raw\n\n" +
                std::string(48, '\1'));
  auto r = runCli({"info", (dir / "v.nrrd").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"NRRD (reader: voxflow)", "4 x 3 x 2 i16", "int16", "(2, 3, 4)",
                        "(-10, -20, 30)", "converted from the file's LPS", "257 .. 257"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
  r = runCli({"info", (dir / "v.nrrd").string(), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const YAML::Node json = YAML::Load(r.out);
  EXPECT_EQ(json["format"].as<std::string>(), "NRRD");
  EXPECT_EQ(json["dimensions"][2].as<int>(), 2);
  EXPECT_EQ(json["fileFrame"].as<std::string>(), "LPS");
  EXPECT_EQ(json["firstVoxelCentre"][0].as<double>(), -10.0);
  EXPECT_EQ(json["nonFinite"].as<int>(), 0);
  // A workspace: its sources and ESS generators, read and classified as a run would.
  r = runCli({"info", (sourceDir() / "workspaces/strands_octree.vfw").string(), "--set",
              "source.dimensions=[32,32,32]", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const YAML::Node ws = YAML::Load(r.out);
  ASSERT_EQ(ws["sources"].size(), 1u);
  EXPECT_EQ(ws["sources"][0]["dimensions"][0].as<int>(), 32);
  ASSERT_EQ(ws["essGenerators"].size(), 1u);
  EXPECT_GT(ws["essGenerators"][0]["active"].as<int>(), 0);
  EXPECT_LT(ws["essGenerators"][0]["activeShare"].as<double>(), 1.0);
  EXPECT_EQ(runCli({"info", (dir / "none.nrrd").string()}).code, 1);
  EXPECT_EQ(runCli({"info"}).code, 2);
}
