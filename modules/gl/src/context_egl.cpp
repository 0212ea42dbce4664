// EGL backend, loaded with dlopen: the device platform for a real GPU, else Mesa's surfaceless
// platform (llvmpipe). No window system is involved.
#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif

namespace voxflow::gl::detail {

namespace {

[[noreturn]] void fail(const std::string& msg) {
  throw Error(msg, {}, ErrorKind::Backend);
}

bool hasExtension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

struct EglApi {
  void* lib = nullptr;
  PFNEGLGETPROCADDRESSPROC getProcAddress = nullptr;
  PFNEGLGETERRORPROC getError = nullptr;
  PFNEGLQUERYSTRINGPROC queryString = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLTERMINATEPROC terminate = nullptr;
  PFNEGLBINDAPIPROC bindApi = nullptr;
  PFNEGLCHOOSECONFIGPROC chooseConfig = nullptr;
  PFNEGLCREATECONTEXTPROC createContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroyContext = nullptr;
  PFNEGLMAKECURRENTPROC makeCurrent = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay = nullptr;
  PFNEGLQUERYDEVICESEXTPROC queryDevices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC queryDeviceString = nullptr;

  std::string errorText() const {
    return getError ? "EGL error 0x" +
                          [](EGLint e) {
                            char b[16];
                            std::snprintf(b, sizeof b, "%04X", static_cast<unsigned>(e));
                            return std::string(b);
                          }(getError())
                    : std::string("EGL error");
  }
};

std::string eglLibraryName() {
  const char* env = std::getenv("VOXFLOW_EGL_LIBRARY");
  return env && *env ? env : "libEGL.so.1";
}

// Loaded once per library name ($VOXFLOW_EGL_LIBRARY may name another one).
const EglApi& eglApi() {
  static std::map<std::string, EglApi> cache;
  const std::string name = eglLibraryName();
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  EglApi api = [&] {
    EglApi a;
    a.lib = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!a.lib) return a;
    auto sym = [&](auto& fn, const char* n) {
      fn = reinterpret_cast<std::decay_t<decltype(fn)>>(dlsym(a.lib, n));
    };
    sym(a.getProcAddress, "eglGetProcAddress");
    sym(a.getError, "eglGetError");
    sym(a.queryString, "eglQueryString");
    sym(a.initialize, "eglInitialize");
    sym(a.terminate, "eglTerminate");
    sym(a.bindApi, "eglBindAPI");
    sym(a.chooseConfig, "eglChooseConfig");
    sym(a.createContext, "eglCreateContext");
    sym(a.destroyContext, "eglDestroyContext");
    sym(a.makeCurrent, "eglMakeCurrent");
    if (a.getProcAddress) {
      auto ext = [&](auto& fn, const char* n) {
        fn = reinterpret_cast<std::decay_t<decltype(fn)>>(a.getProcAddress(n));
      };
      ext(a.getPlatformDisplay, "eglGetPlatformDisplayEXT");
      ext(a.queryDevices, "eglQueryDevicesEXT");
      ext(a.queryDeviceString, "eglQueryDeviceStringEXT");
    }
    return a;
  }();
  return cache.emplace(name, api).first->second;
}

EglApi const* g_api = nullptr;
void* eglLoader(const char* name) {
  return reinterpret_cast<void*>(g_api->getProcAddress(name));
}

class EglContext final : public Context {
 public:
  EglContext(const EglApi& api, EGLDisplay dpy, EGLContext ctx, const std::string& platform)
      : Context(Backend::Egl), api_(api), dpy_(dpy), ctx_(ctx) {
    g_api = &api_;
    loadFunctions(&eglLoader, platform);
  }
  ~EglContext() override {
    releaseObjects();
    api_.makeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    api_.destroyContext(dpy_, ctx_);
    // eglTerminate is not called: the display is shared with any other context of this
    // process, and terminating it would pull them down too.
  }
  void makeCurrentImpl() override {
    if (!api_.makeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) {
      fail("eglMakeCurrent failed: " + api_.errorText());
    }
  }
  void releaseCurrentImpl() override {
    api_.makeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

 private:
  const EglApi& api_;
  EGLDisplay dpy_;
  EGLContext ctx_;
};

// Initialises `dpy` and makes a current 4.5 core context on it, or explains why not.
std::shared_ptr<Context> contextOn(const EglApi& api, EGLDisplay dpy, const std::string& platform) {
  if (dpy == EGL_NO_DISPLAY) fail(platform + ": no display (" + api.errorText() + ")");
  EGLint major = 0, minor = 0;
  if (!api.initialize(dpy, &major, &minor)) {
    fail(platform + ": eglInitialize failed (" + api.errorText() + ")");
  }
  const char* exts = api.queryString(dpy, EGL_EXTENSIONS);
  if (!hasExtension(exts, "EGL_KHR_surfaceless_context")) {
    fail(platform + ": EGL_KHR_surfaceless_context is missing");
  }
  if (!api.bindApi(EGL_OPENGL_API)) fail(platform + ": eglBindAPI(OpenGL) failed");
  EGLConfig config = nullptr;
  if (!hasExtension(exts, "EGL_KHR_no_config_context")) {
    const EGLint attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT, EGL_NONE};
    EGLint n = 0;
    if (!api.chooseConfig(dpy, attribs, &config, 1, &n) || n < 1) {
      fail(platform + ": no OpenGL-capable EGL config");
    }
  }
  const EGLint ctxAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                               4,
                               EGL_CONTEXT_MINOR_VERSION,
                               5,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  EGLContext ctx = api.createContext(dpy, config, EGL_NO_CONTEXT, ctxAttribs);
  if (ctx == EGL_NO_CONTEXT) {
    fail(platform + ": cannot create an OpenGL 4.5 core context (" + api.errorText() + ")");
  }
  if (!api.makeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    api.destroyContext(dpy, ctx);
    fail(platform + ": eglMakeCurrent failed (" + api.errorText() + ")");
  }
  return std::make_shared<EglContext>(
      api, dpy, ctx, platform + ", EGL " + std::to_string(major) + "." + std::to_string(minor));
}

}  // namespace

std::shared_ptr<Context> createEglContext() {
  const EglApi& api = eglApi();
  if (!api.lib) fail("cannot load " + eglLibraryName() + " (not found)");
  if (!api.getProcAddress || !api.initialize || !api.createContext) {
    fail("the EGL library lacks core entry points");
  }
  const char* clientExts = api.queryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!api.getPlatformDisplay) fail("eglGetPlatformDisplayEXT is missing");

  std::string reasons;
  // 1. The device platform, for hardware devices (Mesa's software device is skipped here so
  //    that a machine without a GPU takes the surfaceless path below).
  if (api.queryDevices && hasExtension(clientExts, "EGL_EXT_platform_device")) {
    EGLint count = 0;
    api.queryDevices(0, nullptr, &count);
    std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(std::max(count, 0)));
    if (count > 0 && api.queryDevices(count, devices.data(), &count)) {
      for (EGLint i = 0; i < count; ++i) {
        const char* devExts =
            api.queryDeviceString ? api.queryDeviceString(devices[i], EGL_EXTENSIONS) : nullptr;
        if (hasExtension(devExts, "EGL_MESA_device_software")) continue;
        try {
          EGLDisplay dpy = api.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          return contextOn(api, dpy, "EGL device " + std::to_string(i));
        } catch (const Error& e) {
          reasons += e.message() + "; ";
        }
      }
    }
  }
  // 2. Mesa's surfaceless platform.
  if (hasExtension(clientExts, "EGL_MESA_platform_surfaceless")) {
    try {
      EGLDisplay dpy =
          api.getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
      return contextOn(api, dpy, "EGL surfaceless");
    } catch (const Error& e) {
      reasons += e.message();
    }
  } else {
    reasons += "EGL_MESA_platform_surfaceless is not offered";
  }
  fail(reasons);
}

}  // namespace voxflow::gl::detail
