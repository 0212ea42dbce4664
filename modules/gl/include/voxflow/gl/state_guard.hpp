#pragma once
// Saves the GL state voxflow's processors change and restores it on destruction, so rendering
// inside a host's context (Context::adopt, e.g. in a VTK application) leaves the host's state
// as it found it (docs/conventions.md §6).
#include <array>

#include "voxflow/gl/gl.hpp"

namespace voxflow::gl {

class StateGuard {
 public:
  // Texture and image units voxflow uses are saved; raise these if processors use more.
  static constexpr int kTextureUnits = 8;
  static constexpr int kImageUnits = 4;
  static constexpr int kBufferBindings = 4;

  StateGuard();
  ~StateGuard();
  StateGuard(const StateGuard&) = delete;
  StateGuard& operator=(const StateGuard&) = delete;

 private:
  struct ImageBinding {
    GLint name, level, layered, layer, access, format;
  };
  GLint program_ = 0, activeTexture_ = 0, drawFbo_ = 0, readFbo_ = 0, vao_ = 0;
  GLint viewport_[4] = {0, 0, 0, 0};
  GLint packAlignment_ = 4, unpackAlignment_ = 4;
  std::array<std::array<GLint, 4>, kTextureUnits> textures_{};  // 1D, 2D, 2D array, 3D
  std::array<ImageBinding, kImageUnits> images_{};
  std::array<GLint, kBufferBindings> ssbos_{};
  GLint ssboGeneric_ = 0;
};

}  // namespace voxflow::gl
