// OSMesa backend (Mesa's off-screen software rasteriser), loaded with dlopen.
#include <dlfcn.h>

#include <GL/osmesa.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"

namespace voxflow::gl::detail {

namespace {

[[noreturn]] void fail(const std::string& msg) { throw Error(msg, {}, ErrorKind::Backend); }

struct OSMesaApi {
  void* lib = nullptr;
  std::string libName;
  OSMesaContext (*createContextAttribs)(const int*, OSMesaContext) = nullptr;
  GLboolean (*makeCurrent)(OSMesaContext, void*, GLenum, GLsizei, GLsizei) = nullptr;
  void (*destroyContext)(OSMesaContext) = nullptr;
  OSMESAproc (*getProcAddress)(const char*) = nullptr;
};

const OSMesaApi& osmesaApi() {
  static OSMesaApi api = [] {
    OSMesaApi a;
    const char* env = std::getenv("VOXFLOW_OSMESA_LIBRARY");
    std::vector<std::string> names;
    if (env && *env) {
      names = {env};
    } else {
      names = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
    }
    for (const auto& n : names) {
      a.libName = n;
      if ((a.lib = dlopen(n.c_str(), RTLD_NOW | RTLD_LOCAL))) break;
    }
    if (!a.lib) return a;
    auto sym = [&](auto& fn, const char* n) {
      fn = reinterpret_cast<std::decay_t<decltype(fn)>>(dlsym(a.lib, n));
    };
    sym(a.createContextAttribs, "OSMesaCreateContextAttribs");
    sym(a.makeCurrent, "OSMesaMakeCurrent");
    sym(a.destroyContext, "OSMesaDestroyContext");
    sym(a.getProcAddress, "OSMesaGetProcAddress");
    return a;
  }();
  return api;
}

void* osmesaLoader(const char* name) {
  return reinterpret_cast<void*>(osmesaApi().getProcAddress(name));
}

class OSMesaGLContext final : public Context {
 public:
  explicit OSMesaGLContext(OSMesaContext ctx) : Context(Backend::OSMesa), ctx_(ctx) {
    makeCurrentImpl();
    loadFunctions(&osmesaLoader, "OSMesa");
  }
  ~OSMesaGLContext() override {
    releaseObjects();
    osmesaApi().destroyContext(ctx_);
  }
  void makeCurrentImpl() override {
    // OSMesa needs a colour buffer to be current; rendering goes to framebuffer objects, so a
    // single pixel suffices.
    if (!osmesaApi().makeCurrent(ctx_, pixel_, GL_UNSIGNED_BYTE, 1, 1)) {
      fail("OSMesaMakeCurrent failed");
    }
  }

 private:
  OSMesaContext ctx_;
  unsigned char pixel_[4] = {0, 0, 0, 0};
};

}  // namespace

std::shared_ptr<Context> createOSMesaContext() {
  const OSMesaApi& api = osmesaApi();
  if (!api.lib) fail("cannot load " + api.libName + " (not found)");
  if (!api.createContextAttribs || !api.makeCurrent || !api.getProcAddress) {
    fail(api.libName + " lacks OSMesaCreateContextAttribs (Mesa 11.2 or newer is needed)");
  }
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 4,
                         OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
  OSMesaContext ctx = api.createContextAttribs(attribs, nullptr);
  if (!ctx) fail("cannot create an OpenGL 4.5 core context with " + api.libName);
  try {
    return std::make_shared<OSMesaGLContext>(ctx);
  } catch (...) {
    api.destroyContext(ctx);
    throw;
  }
}

}  // namespace voxflow::gl::detail
