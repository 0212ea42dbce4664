#include "voxflow/gl/state_guard.hpp"

namespace voxflow::gl {

namespace {
constexpr GLenum kTargets[4] = {GL_TEXTURE_1D, GL_TEXTURE_2D, GL_TEXTURE_2D_ARRAY, GL_TEXTURE_3D};
constexpr GLenum kBindings[4] = {GL_TEXTURE_BINDING_1D, GL_TEXTURE_BINDING_2D,
                                 GL_TEXTURE_BINDING_2D_ARRAY, GL_TEXTURE_BINDING_3D};
}  // namespace

StateGuard::StateGuard() {
  glGetIntegerv(GL_CURRENT_PROGRAM, &program_);
  glGetIntegerv(GL_ACTIVE_TEXTURE, &activeTexture_);
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFbo_);
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &readFbo_);
  glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vao_);
  glGetIntegerv(GL_VIEWPORT, viewport_);
  glGetIntegerv(GL_PACK_ALIGNMENT, &packAlignment_);
  glGetIntegerv(GL_UNPACK_ALIGNMENT, &unpackAlignment_);
  for (int u = 0; u < kTextureUnits; ++u) {
    glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(u));
    for (int t = 0; t < 4; ++t) glGetIntegerv(kBindings[t], &textures_[u][t]);
  }
  glActiveTexture(static_cast<GLenum>(activeTexture_));
  for (int i = 0; i < kImageUnits; ++i) {
    const auto ui = static_cast<GLuint>(i);
    ImageBinding& b = images_[i];
    glGetIntegeri_v(GL_IMAGE_BINDING_NAME, ui, &b.name);
    glGetIntegeri_v(GL_IMAGE_BINDING_LEVEL, ui, &b.level);
    glGetIntegeri_v(GL_IMAGE_BINDING_LAYERED, ui, &b.layered);
    glGetIntegeri_v(GL_IMAGE_BINDING_LAYER, ui, &b.layer);
    glGetIntegeri_v(GL_IMAGE_BINDING_ACCESS, ui, &b.access);
    glGetIntegeri_v(GL_IMAGE_BINDING_FORMAT, ui, &b.format);
  }
  for (int i = 0; i < kBufferBindings; ++i) {
    glGetIntegeri_v(GL_SHADER_STORAGE_BUFFER_BINDING, static_cast<GLuint>(i), &ssbos_[i]);
  }
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &ssboGeneric_);
}

StateGuard::~StateGuard() {
  glUseProgram(static_cast<GLuint>(program_));
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(drawFbo_));
  glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(readFbo_));
  glBindVertexArray(static_cast<GLuint>(vao_));
  glViewport(viewport_[0], viewport_[1], viewport_[2], viewport_[3]);
  glPixelStorei(GL_PACK_ALIGNMENT, packAlignment_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, unpackAlignment_);
  for (int u = 0; u < kTextureUnits; ++u) {
    glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(u));
    for (int t = 0; t < 4; ++t) glBindTexture(kTargets[t], static_cast<GLuint>(textures_[u][t]));
  }
  glActiveTexture(static_cast<GLenum>(activeTexture_));
  for (int i = 0; i < kImageUnits; ++i) {
    const ImageBinding& b = images_[i];
    // Format 0 means the unit was never bound; GL rejects 0 as a format, so bind R8 with name 0.
    glBindImageTexture(static_cast<GLuint>(i), static_cast<GLuint>(b.name), b.level,
                       b.layered ? GL_TRUE : GL_FALSE, b.layer, static_cast<GLenum>(b.access),
                       b.format ? static_cast<GLenum>(b.format) : GL_R8);
  }
  for (int i = 0; i < kBufferBindings; ++i) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(i),
                     static_cast<GLuint>(ssbos_[i]));
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(ssboGeneric_));
}

}  // namespace voxflow::gl
