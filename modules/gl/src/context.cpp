#include "voxflow/gl/context.hpp"

#include "voxflow/core/error.hpp"
#include "voxflow/gl/gl.hpp"

namespace voxflow::gl {

std::string toString(Backend b) {
  switch (b) {
    case Backend::Auto:
      return "auto";
    case Backend::Egl:
      return "egl";
    case Backend::OSMesa:
      return "osmesa";
    case Backend::Adopted:
      return "adopted";
  }
  return "?";
}

Backend backendFromString(const std::string& s) {
  if (s == "auto") return Backend::Auto;
  if (s == "egl") return Backend::Egl;
  if (s == "osmesa") return Backend::OSMesa;
  throw Error("unknown GL backend '" + s + "' (expected auto, egl or osmesa)", {},
              ErrorKind::Usage);
}

void checkError(const std::string& what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  std::string name;
  switch (e) {
    case GL_INVALID_ENUM:
      name = "GL_INVALID_ENUM";
      break;
    case GL_INVALID_VALUE:
      name = "GL_INVALID_VALUE";
      break;
    case GL_INVALID_OPERATION:
      name = "GL_INVALID_OPERATION";
      break;
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      name = "GL_INVALID_FRAMEBUFFER_OPERATION";
      break;
    case GL_OUT_OF_MEMORY:
      name = "GL_OUT_OF_MEMORY (the GPU ran out of memory)";
      break;
    default:
      name = "GL error " + std::to_string(e);
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  throw Error(what + ": " + name, {}, ErrorKind::Backend);
}

namespace {
class AdoptedContext final : public Context {
 public:
  AdoptedContext() : Context(Backend::Adopted) {}
  void makeCurrentImpl() override {}  // the host owns currency
};

GLADapiproc trampoline(void* user, const char* name) {
  auto fn = reinterpret_cast<GetProcAddressFn>(user);
  return reinterpret_cast<GLADapiproc>(fn(name));
}
}  // namespace

std::weak_ptr<ContextToken> g_currentToken;  // NOLINT: one current context per process here

Context::~Context() = default;

void Context::makeCurrent() {
  makeCurrentImpl();
  markCurrent();
}

void Context::markCurrent() {
  g_currentToken = token_;
}

std::weak_ptr<ContextToken> Context::currentToken() {
  return g_currentToken;
}

void Context::loadFunctions(GetProcAddressFn getProcAddress, const std::string& platform) {
  markCurrent();
  const int version = gladLoadGLUserPtr(trampoline, reinterpret_cast<void*>(getProcAddress));
  if (version == 0) {
    throw Error(platform + ": could not load OpenGL functions", {}, ErrorKind::Backend);
  }
  const int major = GLAD_VERSION_MAJOR(version);
  const int minor = GLAD_VERSION_MINOR(version);
  auto str = [](GLenum e) {
    const auto* s = reinterpret_cast<const char*>(glGetString(e));
    return std::string(s ? s : "?");
  };
  renderer_ = str(GL_RENDERER);
  if (major * 10 + minor < 45) {
    throw Error(platform + ": OpenGL 4.5 core is needed, the context gives " + str(GL_VERSION) +
                    " (" + renderer_ + ")",
                {}, ErrorKind::Backend);
  }
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3DTextureSize_);
  description_ = platform + " - " + renderer_ + ", OpenGL " + str(GL_VERSION);
  // A host's pending GL error is the host's, not ours: only check contexts voxflow made.
  if (backend_ != Backend::Adopted) checkError("context set-up");
}

std::shared_ptr<Context> Context::create(Backend backend) {
  switch (backend) {
    case Backend::Egl:
      return detail::createEglContext();
    case Backend::OSMesa:
      return detail::createOSMesaContext();
    case Backend::Adopted:
      throw Error("an adopted context is made with Context::adopt", {}, ErrorKind::Usage);
    case Backend::Auto:
      break;
  }
  std::string reasons;
  try {
    return detail::createEglContext();
  } catch (const Error& e) {
    reasons += "EGL: " + e.message();
  }
  try {
    return detail::createOSMesaContext();
  } catch (const Error& e) {
    reasons += "; OSMesa: " + e.message();
  }
  throw Error("no OpenGL 4.5 backend is available (" + reasons + ")", {}, ErrorKind::Backend);
}

std::shared_ptr<Context> Context::adopt(GetProcAddressFn getProcAddress, std::string description) {
  if (!getProcAddress) throw Error("adopting a context needs the host's GetProcAddress");
  auto ctx = std::make_shared<AdoptedContext>();
  ctx->loadFunctions(getProcAddress, description);
  ctx->markCurrent();
  return ctx;
}

}  // namespace voxflow::gl
