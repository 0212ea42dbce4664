// OSMesa backend (Mesa's off-screen software rasteriser), loaded with dlopen.
#include <dlfcn.h>

#include <GL/osmesa.h>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"

namespace voxflow::gl::detail {

namespace {

[[noreturn]] void fail(const std::string& msg) {
  throw Error(msg, {}, ErrorKind::Backend);
}

struct OSMesaApi {
  void* lib = nullptr;
  std::string libName;
  OSMesaContext (*createContextAttribs)(const int*, OSMesaContext) = nullptr;
  GLboolean (*makeCurrent)(OSMesaContext, void*, GLenum, GLsizei, GLsizei) = nullptr;
  void (*destroyContext)(OSMesaContext) = nullptr;
  OSMESAproc (*getProcAddress)(const char*) = nullptr;
};

// Loaded once per library choice ($VOXFLOW_OSMESA_LIBRARY may name another one).
const OSMesaApi& osmesaApi() {
  static std::map<std::string, OSMesaApi> cache;
  const char* env = std::getenv("VOXFLOW_OSMESA_LIBRARY");
  const std::string key = env ? env : "";
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  OSMesaApi api = [&] {
    OSMesaApi a;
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
  return cache.emplace(key, api).first->second;
}

const OSMesaApi* g_api = nullptr;
void* osmesaLoader(const char* name) {
  return reinterpret_cast<void*>(g_api->getProcAddress(name));
}

class OSMesaGLContext final : public Context {
 public:
  OSMesaGLContext(const OSMesaApi& api, OSMesaContext ctx)
      : Context(Backend::OSMesa), api_(api), ctx_(ctx) {
    g_api = &api_;
    makeCurrentImpl();
    loadFunctions(&osmesaLoader, "OSMesa");
  }
  ~OSMesaGLContext() override {
    releaseObjects();
    api_.makeCurrent(nullptr, nullptr, 0, 0, 0);  // release the context before destroying it
    api_.destroyContext(ctx_);
  }
  void makeCurrentImpl() override {
    // OSMesa needs a colour buffer to be current; rendering goes to framebuffer objects, so a
    // single pixel suffices.
    if (!api_.makeCurrent(ctx_, pixel_, GL_UNSIGNED_BYTE, 1, 1)) {
      fail("OSMesaMakeCurrent failed");
    }
  }
  void releaseCurrentImpl() override { api_.makeCurrent(nullptr, nullptr, 0, 0, 0); }

 private:
  const OSMesaApi& api_;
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
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  OSMesaContext ctx = api.createContextAttribs(attribs, nullptr);
  if (!ctx) fail("cannot create an OpenGL 4.5 core context with " + api.libName);
  try {
    return std::make_shared<OSMesaGLContext>(api, ctx);
  } catch (...) {
    api.destroyContext(ctx);
    throw;
  }
}

}  // namespace voxflow::gl::detail
