#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include "gl/gl_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/shader.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
void writeShaders(const TempDir& dir) {
  std::filesystem::create_directories(dir / "lib");
  writeFile(dir / "lib" / "util.glsl", "// util\nfloat twice(float x) { return 2.0 * x; }\n");
  writeFile(dir / "lib" / "broken.glsl",
            "// line 1\n// line 2\nfloat bad() { return undefinedThing; }\n");
  writeFile(dir / "good.comp",
            "#version 450 core\nlayout(local_size_x = 1) in;\n#include \"lib/util.glsl\"\n"
            "layout(std430, binding = 0) buffer B { float v[]; };\n"
            "void main() {\n#ifdef SCALE\n  v[0] = twice(v[0]) * SCALE;\n#else\n  v[0] = "
            "twice(v[0]);\n#endif\n}\n");
  writeFile(dir / "bad.comp",
            "#version 450 core\nlayout(local_size_x = 1) in;\n#include \"lib/broken.glsl\"\nvoid "
            "main() {}\n");
}
}  // namespace

TEST(ShaderSource, IncludesAndDefinesKeepALineMap) {
  TempDir dir;
  writeShaders(dir);
  const auto src = gl::expandShaderSource(dir.path(), "good.comp", {{"SCALE", "3.0"}});
  EXPECT_NE(src.text.find("#define SCALE 3.0"), std::string::npos);
  EXPECT_NE(src.text.find("float twice"), std::string::npos);
  EXPECT_EQ(src.locate(1), "good.comp:1");
  EXPECT_EQ(src.locate(2), "<defines>:0");
  // Then the binding points (voxflow/gl/bindings.hpp), one line each.
  int bindings = 0;
  for (const auto& l : src.lines) bindings += l.file == "<bindings>";
  EXPECT_GT(bindings, 10);
  EXPECT_EQ(src.locate(3), "<bindings>:0");
  EXPECT_NE(src.text.find("#define TEX_VOLUME 2\n"), std::string::npos);
  EXPECT_EQ(src.locate(5 + bindings), "lib/util.glsl:2");
  EXPECT_THROW(gl::expandShaderSource(dir.path(), "missing.comp", {}), Error);
}

TEST(ShaderSource, InfoLogsMapToOriginalLines) {
  gl::ExpandedSource src;
  src.lines = {{"a.comp", 1}, {"lib/x.glsl", 7}};
  EXPECT_EQ(gl::mapInfoLog("0:2(5): error: oops\n", src), "lib/x.glsl:7: error: oops\n");
  EXPECT_EQ(gl::mapInfoLog("0(2) : error C1: oops\n", src), "lib/x.glsl:7: error C1: oops\n");
}

class Shaders : public BothBackends {
 protected:
  void SetUp() override { ctx_ = gl::Context::create(GetParam()); }
  std::shared_ptr<gl::Context> ctx_;
};

TEST_P(Shaders, CompileErrorsNameTheOriginalFileAndLine) {
  TempDir dir;
  writeShaders(dir);
  gl::ShaderCache cache(dir.path());
  try {
    cache.compute("bad.comp");
    FAIL() << "expected a compile error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().file, (dir / "lib" / "broken.glsl").string());
    EXPECT_EQ(e.context().line, 3);
    EXPECT_NE(std::string(e.what()).find("lib/broken.glsl:3"), std::string::npos) << e.what();
  }
}

TEST_P(Shaders, PermutationsAreCachedAndRun) {
  TempDir dir;
  writeShaders(dir);
  gl::ShaderCache cache(dir.path());
  auto a = cache.compute("good.comp");
  auto b = cache.compute("good.comp");
  auto c = cache.compute("good.comp", {{"SCALE", "3.0"}});
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(cache.compileCount(), 2u);
  const float one = 1.0f;
  gl::Buffer buf(sizeof(float), &one);
  buf.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  c->dispatchCovering({1, 1, 1}, {1, 1, 1});
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  float out = 0.0f;
  buf.download(0, sizeof(float), &out);
  EXPECT_FLOAT_EQ(out, 6.0f);
}

TEST_P(Shaders, ShippedShadersCompileInEveryVariant) {
  gl::ShaderCache cache;
  EXPECT_NO_THROW(cache.compute("entry_exit_points.comp"));
  for (const char* format : {"rgba32f", "rgba8"}) {
    EXPECT_NO_THROW(cache.compute("volume_raycaster.comp", {{"OUTPUT_FORMAT", format}}));
    EXPECT_NO_THROW(
        cache.compute("volume_raycaster.comp", {{"OUTPUT_FORMAT", format}, {"SHADING", "1"}}));
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(Shaders);

// Strict uniforms (the test suite's setting): a name no source declares is an error, a declared
// one the compiler removed is not (it depends on the defines), and a live one is set.
TEST_P(Shaders, UniformsNoSourceDeclaresAreErrors) {
  TempDir dir;
  writeFile(
      dir / "u.comp",
      "#version 450 core\nlayout(local_size_x = 1) in;\n"
      "layout(std430, binding = 0) buffer B { float v[]; };\n"
      "uniform float gain;\nuniform vec3 unused;\nlayout(location = 3) uniform int levels[4];\n"
      "void main() { v[0] = gain * float(levels[1]); }\n");
  gl::ShaderCache cache(dir.path());
  auto p = cache.compute("u.comp");
  ASSERT_TRUE(gl::strictUniforms());
  EXPECT_NO_THROW(p->set("gain", 2.0f));
  EXPECT_NO_THROW(p->set("unused", glm::vec3(1.0f)));  // declared, compiled out
  EXPECT_NO_THROW(p->location("levels[1]"));
  EXPECT_TRUE(p->declares("levels[2]"));
  const std::string m = errorMessage([&] { p->set("gian", 2.0f); });
  EXPECT_NE(m.find("uniform 'gian' is not declared in u.comp"), std::string::npos) << m;
}

// ...and a live uniform nothing set is an error at dispatch (it would read 0 without a word),
// once set it is not; samplers and images, set by their layout bindings, never are.
TEST_P(Shaders, LiveUniformsNothingSetAreErrorsAtDispatch) {
  TempDir dir;
  writeFile(dir / "s.comp",
            "#version 450 core\nlayout(local_size_x = 1) in;\n"
            "layout(std430, binding = 0) buffer B { float v[]; };\n"
            "layout(binding = 0) uniform sampler2D image;\n"
            "uniform float gain;\nuniform float offset;\nuniform int levels[2];\n"
            "void main() { v[0] = gain * texture(image, vec2(0.5)).r + offset + "
            "float(levels[1]); }\n");
  gl::ShaderCache cache(dir.path());
  auto p = cache.compute("s.comp");
  const float zero = 0.0f;
  gl::Buffer buf(sizeof(float), &zero);
  buf.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  p->set("gain", 2.0f);
  const std::string m = errorMessage([&] { p->dispatchCovering({1, 1, 1}, {1, 1, 1}); });
  EXPECT_NE(m.find("uses uniforms nothing set"), std::string::npos) << m;
  EXPECT_NE(m.find("offset"), std::string::npos) << m;
  EXPECT_NE(m.find("levels"), std::string::npos) << m;
  EXPECT_EQ(m.find("gain"), std::string::npos) << m;
  EXPECT_EQ(m.find("image"), std::string::npos) << m;
  p->set("offset", 1.0f);
  glProgramUniform1i(p->id(), p->location("levels[1]"), 3);
  EXPECT_NO_THROW(p->dispatchCovering({1, 1, 1}, {1, 1, 1}));
}

// Binding points are defined once (voxflow/gl/bindings.hpp) and reach GLSL as #defines: no
// shader under glsl/ and no C++ outside the gl module's own probes names one by a bare number.
TEST(Shaders, BindingPointsAreNamed) {
  namespace fs = std::filesystem;
  const std::regex glslNumber(R"(binding\s*=\s*[0-9])");
  const std::regex cppNumber(
      R"((\bbind|bindImage)\(\s*[0-9]|bindBase\(\s*GL_[A-Z_]+\s*,\s*[0-9]|bind\([^;]*,\s*[0-9]+\s*,\s*[0-9])");
  int shaders = 0, sources = 0;
  for (const auto& e : fs::recursive_directory_iterator(voxflow::test::sourceDir() / "glsl")) {
    if (!e.is_regular_file()) continue;
    ++shaders;
    const std::string text = voxflow::test::readFile(e.path());
    EXPECT_FALSE(std::regex_search(text, glslNumber)) << e.path() << " binds by a bare number";
  }
  for (const char* top : {"processors", "modules", "integrations"}) {
    for (const auto& e : fs::recursive_directory_iterator(voxflow::test::sourceDir() / top)) {
      if (!e.is_regular_file() || e.path().extension() != ".cpp") continue;
      if (e.path().string().find("modules/gl/src/") != std::string::npos &&
          e.path().filename() != "entry_exit.cpp") {
        continue;  // the gl module's self-contained probes and generic objects
      }
      ++sources;
      const std::string text = voxflow::test::readFile(e.path());
      EXPECT_FALSE(std::regex_search(text, cppNumber)) << e.path() << " binds by a bare number";
    }
  }
  EXPECT_GT(shaders, 10);
  EXPECT_GT(sources, 50);
}

// Every shader of glsl/ is built into the library, byte for byte: a program needs no source
// tree (an installed or moved one finds its shaders), and an empty root reads the embedded set.
TEST(ShaderSource, TheEmbeddedShadersAreTheSourceTreesGlslFiles) {
  const std::filesystem::path glsl = sourceDir() / "glsl";
  int compared = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(glsl)) {
    if (!e.is_regular_file()) continue;
    const std::string file = std::filesystem::relative(e.path(), glsl).generic_string();
    SCOPED_TRACE(file);
    EXPECT_EQ(gl::expandShaderSource({}, file, {}).text,
              gl::expandShaderSource(glsl, file, {}).text);
    ++compared;
  }
  EXPECT_GE(compared, 15);
  const std::string e = errorMessage([] { gl::expandShaderSource({}, "nope.comp", {}); });
  EXPECT_NE(e.find("glsl/nope.comp"), std::string::npos) << e;
}
