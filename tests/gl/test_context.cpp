#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "gl/gl_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/objects.hpp"

using namespace voxflow;
using namespace voxflow::test;

class GLContext : public BothBackends {};

TEST_P(GLContext, CreatesA45CoreContext) {
  auto ctx = gl::Context::create(GetParam());
  EXPECT_EQ(ctx->backend(), GetParam());
  GLint major = 0, minor = 0, profile = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_GE(major * 10 + minor, 45);
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  EXPECT_GE(ctx->max3DTextureSize(), 256);
  EXPECT_FALSE(ctx->description().empty());
}

TEST_P(GLContext, ObjectsOutlivingTheContextDoNotCrash) {
  std::unique_ptr<gl::Texture> tex;
  {
    auto ctx = gl::Context::create(GetParam());
    tex = std::make_unique<gl::Texture>(GL_TEXTURE_2D, GL_RGBA8, glm::ivec3(4, 4, 1));
  }
  tex.reset();  // context gone: the delete is skipped
  SUCCEED();
}

VOXFLOW_INSTANTIATE_BACKENDS(GLContext);

TEST(GLContextAuto, PrefersEgl) {
  auto ctx = gl::Context::create(gl::Backend::Auto);
  EXPECT_EQ(ctx->backend(), gl::Backend::Egl);
}

TEST(GLContextAuto, NoBackendAvailableIsAClearError) {
  setenv("VOXFLOW_EGL_LIBRARY", "/nonexistent/libEGL.so.1", 1);
  setenv("VOXFLOW_OSMESA_LIBRARY", "/nonexistent/libOSMesa.so.8", 1);
  try {
    gl::Context::create(gl::Backend::Auto);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::Backend);
    EXPECT_NE(m.find("no OpenGL 4.5 backend is available"), std::string::npos) << m;
    EXPECT_NE(m.find("EGL: cannot load /nonexistent/libEGL.so.1"), std::string::npos) << m;
    EXPECT_NE(m.find("OSMesa: cannot load /nonexistent/libOSMesa.so.8"), std::string::npos) << m;
  }
  unsetenv("VOXFLOW_EGL_LIBRARY");
  unsetenv("VOXFLOW_OSMESA_LIBRARY");
}

namespace {
void* hostGetProcAddress(const char* name) {
  static void* lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
  using Fn = void* (*)(const char*);
  static auto fn = reinterpret_cast<Fn>(dlsym(lib, "eglGetProcAddress"));
  return fn(name);
}
}  // namespace

TEST(GLContextAdopt, UsesTheHostsCurrentContext) {
  // Stand-in for a host application (VTK): it made a context current and hands over its loader.
  auto host = gl::Context::create(gl::Backend::Egl);
  auto adopted = gl::Context::adopt(&hostGetProcAddress, "test host");
  EXPECT_EQ(adopted->backend(), gl::Backend::Adopted);
  EXPECT_EQ(adopted->renderer(), host->renderer());
  gl::Texture t(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(2, 2, 1), GL_NEAREST);
  const std::vector<float> px(16, 0.5f);
  t.upload(GL_RGBA, GL_FLOAT, px.data());
  std::vector<float> back;
  t.download(GL_RGBA, GL_FLOAT, back);
  EXPECT_EQ(back, px);
  EXPECT_THROW(gl::Context::adopt(nullptr), Error);
}

TEST(GLContextErrors, GlErrorsBecomeExceptions) {
  auto ctx = gl::Context::create(gl::Backend::Auto);
  glBindTexture(0x1234, 0);  // invalid target
  EXPECT_THROW(gl::checkError("binding"), Error);
  EXPECT_NO_THROW(gl::checkError("after"));  // the error was consumed
  EXPECT_THROW(gl::backendFromString("vulkan"), Error);
}

#include "processors/processor_test_util.hpp"
#include "voxflow/gl/state_guard.hpp"

TEST(GLContextAdopt, RenderingInAHostContextLeavesItsStateAsFound) {
  auto host = gl::Context::create(gl::Backend::Egl);
  // The host's own state: a program, a framebuffer, textures, an image unit, a viewport.
  gl::Texture hostTex(GL_TEXTURE_2D, GL_RGBA8, {4, 4, 1});
  gl::Texture hostTex3(GL_TEXTURE_3D, GL_R8, {2, 2, 2});
  gl::Framebuffer hostFbo;
  hostFbo.attachColor(0, hostTex);
  gl::ShaderCache hostShaders;  // stands in for the host's own program
  auto hostProgramObject = hostShaders.compute("entry_exit_points.comp");
  const GLuint hostProgram = hostProgramObject->id();
  glUseProgram(hostProgram);
  hostFbo.bind();
  glViewport(1, 2, 3, 4);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, hostTex.id());
  glBindTexture(GL_TEXTURE_3D, hostTex3.id());
  glActiveTexture(GL_TEXTURE5);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 8);

  auto adopted = gl::Context::adopt(&hostGetProcAddress, "test host");
  {
    gl::StateGuard guard;
    TempDir dir;
    writeFile(dir / "w.vfw", smallWorkspace("out.png", 16));
    auto net = loadWorkspace(dir / "w.vfw");
    EvaluationContext ctx;
    ctx.provideInstance<gl::Context>(adopted);
    ctx.provide<gl::ShaderCache>([] { return std::make_shared<gl::ShaderCache>(); });
    Evaluator(*net).evaluate(ctx);
    EXPECT_TRUE(std::filesystem::exists(dir / "out.png"));
  }
  GLint v = 0, vp[4];
  glGetIntegerv(GL_CURRENT_PROGRAM, &v);
  EXPECT_EQ(static_cast<GLuint>(v), hostProgram);
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &v);
  EXPECT_EQ(static_cast<GLuint>(v), hostFbo.id());
  glGetIntegerv(GL_VIEWPORT, vp);
  EXPECT_EQ(vp[2], 3);
  glGetIntegerv(GL_ACTIVE_TEXTURE, &v);
  EXPECT_EQ(v, GL_TEXTURE5);
  glActiveTexture(GL_TEXTURE2);
  glGetIntegerv(GL_TEXTURE_BINDING_2D, &v);
  EXPECT_EQ(static_cast<GLuint>(v), hostTex.id());
  glGetIntegerv(GL_TEXTURE_BINDING_3D, &v);
  EXPECT_EQ(static_cast<GLuint>(v), hostTex3.id());
  glActiveTexture(GL_TEXTURE0);
  glGetIntegerv(GL_TEXTURE_BINDING_3D, &v);
  EXPECT_EQ(v, 0);  // voxflow used unit 0 for entry points; the host had nothing there
  glGetIntegerv(GL_UNPACK_ALIGNMENT, &v);
  EXPECT_EQ(v, 8);
  glGetIntegeri_v(GL_IMAGE_BINDING_NAME, 0, &v);
  EXPECT_EQ(v, 0);
  EXPECT_NO_THROW(gl::checkError("after restoring"));
}
