#pragma once
// RAII wrappers for GL objects (DSA, GL 4.5). Each holds its context's token weakly and skips
// the delete once that context is gone, so destruction order never crashes.
#include <cstddef>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/gl.hpp"

namespace voxflow::gl {

// Bytes of texture and buffer storage voxflow holds on the GPU (all contexts), for benchmarks.
std::size_t gpuBytesLive();
std::size_t gpuBytesPeak();
void resetGpuBytesPeak();  // the peak restarts from the live count

class Object {
 public:
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  GLuint id() const { return id_; }

 protected:
  Object() : token_(Context::currentToken()) {}
  ~Object() = default;
  bool contextAlive() const { return !token_.expired(); }
  GLuint id_ = 0;

 private:
  std::weak_ptr<ContextToken> token_;
};

// Throws voxflow::Error (kind Input) when a texture of `size` is beyond the current context's
// GL_MAX_TEXTURE_SIZE, GL_MAX_3D_TEXTURE_SIZE or GL_MAX_ARRAY_TEXTURE_LAYERS. Texture's
// constructor calls it; processors call it first to name the property that set the size.
void checkTextureLimits(GLenum target, glm::ivec3 size);

// 1D, 2D, 2D array or 3D texture with immutable storage.
class Texture : public Object {
 public:
  // `size.z` is the depth (3D) or layer count (2D array); unused dimensions are 1.
  Texture(GLenum target, GLenum internalFormat, glm::ivec3 size, GLenum filter = GL_LINEAR,
          GLenum wrap = GL_CLAMP_TO_EDGE);
  ~Texture();
  GLenum target() const { return target_; }
  GLenum internalFormat() const { return internalFormat_; }
  glm::ivec3 size() const { return size_; }
  std::size_t byteSize() const;

  // Uploads the whole texture from tightly packed `data` of `format`/`type`.
  void upload(GLenum format, GLenum type, const void* data);
  // Reads level 0 back as `format`/`type` into `out` (resized to fit).
  void download(GLenum format, GLenum type, std::vector<float>& out) const;
  void bind(GLuint unit) const { glBindTextureUnit(unit, id_); }
  void bindImage(GLuint unit, GLenum access, GLint layer = -1) const;

 private:
  GLenum target_;
  GLenum internalFormat_;
  glm::ivec3 size_;
  std::size_t accounted_ = 0;
};

// Sampler state that overrides a texture's own filtering on the unit it is bound to.
class Sampler : public Object {
 public:
  explicit Sampler(GLenum filter);
  ~Sampler();
  void bind(GLuint unit) const { glBindSampler(unit, id_); }
  static void unbind(GLuint unit) { glBindSampler(unit, 0); }
};

class Framebuffer : public Object {
 public:
  Framebuffer();
  ~Framebuffer();
  void attachColor(int index, const Texture& t, GLint layer = -1);
  void attachDepth(const Texture& t);
  // Throws a Backend-kind voxflow::Error when incomplete.
  void checkComplete() const;
  void bind() const { glBindFramebuffer(GL_FRAMEBUFFER, id_); }
};

// A buffer object (SSBO, UBO, vertex data) with immutable storage.
class Buffer : public Object {
 public:
  Buffer(std::size_t bytes, const void* data = nullptr, GLbitfield flags = GL_DYNAMIC_STORAGE_BIT);
  ~Buffer();
  std::size_t byteSize() const { return bytes_; }
  void upload(std::size_t offset, std::size_t bytes, const void* data);
  void download(std::size_t offset, std::size_t bytes, void* out) const;
  void bindBase(GLenum target, GLuint index) const { glBindBufferBase(target, index, id_); }

 private:
  std::size_t bytes_;
};

// A buffer texture (GL_TEXTURE_BUFFER) over the whole of `buffer`, which it keeps alive: shaders
// read it with texelFetch, which llvmpipe gathers faster than storage-buffer loads. Throws
// voxflow::Error (kind Input) when the buffer holds more texels than GL_MAX_TEXTURE_BUFFER_SIZE.
class BufferTexture : public Object {
 public:
  BufferTexture(std::shared_ptr<const Buffer> buffer, GLenum internalFormat);
  ~BufferTexture();
  void bind(GLuint unit) const { glBindTextureUnit(unit, id_); }

 private:
  std::shared_ptr<const Buffer> buffer_;
};

// GPU time of a stretch of work from two GL_TIMESTAMP queries (they nest and overlap freely,
// unlike GL_TIME_ELAPSED). end() also waits for the GPU (glFinish) so that the caller's wall
// time includes the GPU work it started.
class TimerQuery : public Object, public voxflow::GpuTimer {
 public:
  // With `timestamps` false (a backend whose timestamps mean nothing, like OSMesa), only the
  // wait at end() remains and resultMs() reports "not measured".
  explicit TimerQuery(bool timestamps = true);
  ~TimerQuery() override;
  void begin() override;
  void end() override;
  double resultMs() override;

 private:
  GLuint end_ = 0;
  bool timestamps_;
  bool started_ = false;
  bool ended_ = false;
};

}  // namespace voxflow::gl
