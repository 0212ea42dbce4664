#pragma once
// Headless OpenGL 4.5 core contexts (docs/conventions.md §6): EGL (the device platform on a GPU,
// Mesa's surfaceless platform otherwise), OSMesa, or a context a host application made current. The
// backend libraries are loaded at run time, so one binary serves every backend and a missing
// library is a clear error rather than a failure to start.
#include <memory>
#include <string>

#include "voxflow/core/identity.hpp"

namespace voxflow::gl {

enum class Backend { Auto, Egl, OSMesa, Adopted };
std::string toString(Backend b);
Backend backendFromString(const std::string& s);  // "auto", "egl", "osmesa"

using GetProcAddressFn = void* (*)(const char* name);

// A token that GL objects hold weakly: once the context is gone they skip deleting their names.
struct ContextToken {};

class Context {
 public:
  // Creates and makes current a context on `backend` (Auto: EGL, then OSMesa). Throws a
  // Backend-kind voxflow::Error listing why each backend failed.
  static std::shared_ptr<Context> create(Backend backend = Backend::Auto);
  // Uses the context the host made current; `getProcAddress` is the host's loader.
  static std::shared_ptr<Context> adopt(GetProcAddressFn getProcAddress,
                                        std::string description = "host context");

  virtual ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  Backend backend() const { return backend_; }
  // e.g. "EGL surfaceless (Mesa) — llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile)"
  const std::string& description() const { return description_; }
  const std::string& renderer() const { return renderer_; }
  int max3DTextureSize() const { return max3DTextureSize_; }
  // Makes this the current context of the calling thread (and the owner of new GL objects).
  void makeCurrent();
  // Makes no context current on the calling thread, so that another thread can make this one
  // current (EGL refuses a context current elsewhere). An adopted context is the host's: no-op.
  void releaseCurrent() { releaseCurrentImpl(); }
  // Token of the context GL objects are being created in.
  static std::weak_ptr<ContextToken> currentToken();

  std::weak_ptr<ContextToken> token() const { return token_; }
  // This context's objects' identity (core/identity.hpp): what a cache of GL objects keys on.
  // Renewed when the objects are released, so a cache made before is not taken for current.
  std::uint64_t identity() const { return identity_; }

  // Set by gl::filtersExactly on its first call: -1 not probed yet, 0 or 1.
  mutable int exactFilteringProbe = -1;
  // Set by gl::loopIterationLimit on its first call: -1 not probed yet, 0 none found.
  mutable int loopLimitProbe = -1;
  static bool isAlive(const std::weak_ptr<ContextToken>& t) { return !t.expired(); }

 protected:
  explicit Context(Backend b) : backend_(b), token_(std::make_shared<ContextToken>()) {}
  // Loads GL through `getProcAddress` and checks for 4.5 core; throws otherwise.
  void loadFunctions(GetProcAddressFn getProcAddress, const std::string& platform);
  void releaseObjects() {
    token_.reset();
    identity_ = nextIdentity();
  }
  virtual void makeCurrentImpl() = 0;
  virtual void releaseCurrentImpl() {}
  void markCurrent();

 private:
  Backend backend_;
  std::string description_;
  std::string renderer_;
  int max3DTextureSize_ = 0;
  std::shared_ptr<ContextToken> token_;
  std::uint64_t identity_ = nextIdentity();
};

namespace detail {
std::shared_ptr<Context> createEglContext();     // throws with the reason
std::shared_ptr<Context> createOSMesaContext();  // throws with the reason
}  // namespace detail

}  // namespace voxflow::gl
