#include "voxflow/gl/objects.hpp"

#include <algorithm>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::gl {

namespace {
std::size_t g_live = 0;  // GL objects are made on the thread that owns the context
std::size_t g_peak = 0;
void account(std::size_t add, std::size_t remove) {
  g_live = g_live + add - remove;
  g_peak = std::max(g_peak, g_live);
}

std::size_t bytesPerTexel(GLenum internalFormat) {
  switch (internalFormat) {
    case GL_R8:
      return 1;
    case GL_R16:
    case GL_R16_SNORM:
    case GL_R16F:
      return 2;
    case GL_R32F:
    case GL_RGBA8:
    case GL_DEPTH_COMPONENT32F:
    case GL_DEPTH24_STENCIL8:
      return 4;
    case GL_RGBA16I:
    case GL_RGBA16F:
      return 8;
    case GL_RGBA32F:
      return 16;
    default:
      return 4;
  }
}
}  // namespace

std::size_t gpuBytesLive() {
  return g_live;
}
std::size_t gpuBytesPeak() {
  return g_peak;
}
void resetGpuBytesPeak() {
  g_peak = g_live;
}

void checkTextureLimits(GLenum target, glm::ivec3 size) {
  // Past the driver's limits glTextureStorage* fails with a bare GL_INVALID_VALUE: say which
  // limit, and let the caller's context name the property that set the size.
  auto limit = [](GLenum name) {
    GLint v = 0;
    glGetIntegerv(name, &v);
    return v;
  };
  auto refuse = [&](int value, GLint max, const char* what, const char* name) {
    throw Error("a " + std::to_string(size.x) + " x " + std::to_string(size.y) +
                (size.z > 1 ? " x " + std::to_string(size.z) : std::string()) +
                " texture is beyond this GL's limit: " + std::to_string(value) + " " + what +
                " where " + name + " is " + std::to_string(max));
  };
  if (target == GL_TEXTURE_3D) {
    const GLint max = limit(GL_MAX_3D_TEXTURE_SIZE);
    for (int a = 0; a < 3; ++a) {
      if (size[a] > max) refuse(size[a], max, "voxels", "GL_MAX_3D_TEXTURE_SIZE");
    }
    return;
  }
  const GLint max = limit(GL_MAX_TEXTURE_SIZE);
  const int sides = target == GL_TEXTURE_1D ? 1 : 2;
  for (int a = 0; a < sides; ++a) {
    if (size[a] > max) refuse(size[a], max, "pixels", "GL_MAX_TEXTURE_SIZE");
  }
  if (target == GL_TEXTURE_2D_ARRAY) {
    const GLint layers = limit(GL_MAX_ARRAY_TEXTURE_LAYERS);
    if (size.z > layers) refuse(size.z, layers, "layers", "GL_MAX_ARRAY_TEXTURE_LAYERS");
  }
}

Texture::Texture(GLenum target, GLenum internalFormat, glm::ivec3 size, GLenum filter, GLenum wrap)
    : target_(target), internalFormat_(internalFormat), size_(size) {
  // The driver's memory is the machine's on llvmpipe: the same budget applies (a 64 x 64-view
  // quilt is refused with its size, not a bad_alloc from deep inside the driver).
  // Counted with the GPU memory already held: three 16 GB textures of a huge quilt each fit a
  // per-object budget, not together.
  const std::uint64_t bytes =
      checkedProduct({std::max(size.x, 0), std::max(size.y, 0), std::max(size.z, 0),
                      static_cast<std::int64_t>(bytesPerTexel(internalFormat))},
                     "texture size");
  requireMemory(checkedSum(bytes, gpuBytesLive(), "GPU memory"),
                "a " + std::to_string(size.x) + " x " + std::to_string(size.y) + " x " +
                    std::to_string(size.z) + " texture (" + formatBytes(bytes) + ", with the " +
                    formatBytes(gpuBytesLive()) + " of textures and buffers already held)");
  checkTextureLimits(target, size);
  glCreateTextures(target, 1, &id_);
  switch (target) {
    case GL_TEXTURE_1D:
      glTextureStorage1D(id_, 1, internalFormat, size.x);
      break;
    case GL_TEXTURE_2D:
      glTextureStorage2D(id_, 1, internalFormat, size.x, size.y);
      break;
    case GL_TEXTURE_2D_ARRAY:
    case GL_TEXTURE_3D:
      glTextureStorage3D(id_, 1, internalFormat, size.x, size.y, size.z);
      break;
    default:
      throw Error("unsupported texture target", {}, ErrorKind::Backend);
  }
  glTextureParameteri(id_, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(id_, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(id_, GL_TEXTURE_WRAP_S, static_cast<GLint>(wrap));
  glTextureParameteri(id_, GL_TEXTURE_WRAP_T, static_cast<GLint>(wrap));
  glTextureParameteri(id_, GL_TEXTURE_WRAP_R, static_cast<GLint>(wrap));
  checkError("creating a " + std::to_string(size.x) + " x " + std::to_string(size.y) + " x " +
             std::to_string(size.z) + " texture");
  accounted_ = byteSize();
  account(accounted_, 0);
}

Texture::~Texture() {
  account(0, accounted_);
  if (contextAlive() && id_) glDeleteTextures(1, &id_);
}

std::size_t Texture::byteSize() const {
  return static_cast<std::size_t>(size_.x) * size_.y * size_.z * bytesPerTexel(internalFormat_);
}

void Texture::upload(GLenum format, GLenum type, const void* data) {
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  switch (target_) {
    case GL_TEXTURE_1D:
      glTextureSubImage1D(id_, 0, 0, size_.x, format, type, data);
      break;
    case GL_TEXTURE_2D:
      glTextureSubImage2D(id_, 0, 0, 0, size_.x, size_.y, format, type, data);
      break;
    default:
      glTextureSubImage3D(id_, 0, 0, 0, 0, size_.x, size_.y, size_.z, format, type, data);
  }
  checkError("uploading a texture");
}

void Texture::download(GLenum format, GLenum type, std::vector<float>& out) const {
  const std::size_t components = format == GL_RGBA ? 4 : 1;
  out.resize(static_cast<std::size_t>(size_.x) * size_.y * size_.z * components);
  if (type != GL_FLOAT) throw Error("Texture::download reads floats only", {}, ErrorKind::Backend);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(id_, 0, format, type, static_cast<GLsizei>(out.size() * sizeof(float)),
                    out.data());
  checkError("reading a texture back");
}

void Texture::bindImage(GLuint unit, GLenum access, GLint layer) const {
  glBindImageTexture(unit, id_, 0, layer < 0 ? GL_TRUE : GL_FALSE, layer < 0 ? 0 : layer, access,
                     internalFormat_);
}

Sampler::Sampler(GLenum filter) {
  glCreateSamplers(1, &id_);
  glSamplerParameteri(id_, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
  glSamplerParameteri(id_, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(filter));
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) {
    glSamplerParameteri(id_, wrap, GL_CLAMP_TO_EDGE);
  }
}
Sampler::~Sampler() {
  if (contextAlive() && id_) glDeleteSamplers(1, &id_);
}

Framebuffer::Framebuffer() {
  glCreateFramebuffers(1, &id_);
}
Framebuffer::~Framebuffer() {
  if (contextAlive() && id_) glDeleteFramebuffers(1, &id_);
}

void Framebuffer::attachColor(int index, const Texture& t, GLint layer) {
  const GLenum att = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(index);
  if (layer >= 0) {
    glNamedFramebufferTextureLayer(id_, att, t.id(), 0, layer);
  } else {
    glNamedFramebufferTexture(id_, att, t.id(), 0);
  }
}

void Framebuffer::attachDepth(const Texture& t) {
  glNamedFramebufferTexture(id_, GL_DEPTH_ATTACHMENT, t.id(), 0);
}

void Framebuffer::checkComplete() const {
  const GLenum s = glCheckNamedFramebufferStatus(id_, GL_FRAMEBUFFER);
  if (s != GL_FRAMEBUFFER_COMPLETE) {
    throw Error("framebuffer incomplete (status 0x" + std::to_string(s) + ")", {},
                ErrorKind::Backend);
  }
}

BufferTexture::BufferTexture(std::shared_ptr<const Buffer> buffer, GLenum internalFormat)
    : buffer_(std::move(buffer)) {
  GLint maxTexels = 0;
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &maxTexels);
  const std::size_t texels = buffer_->byteSize() / bytesPerTexel(internalFormat);
  if (texels > static_cast<std::size_t>(maxTexels)) {
    throw Error("a buffer texture of " + std::to_string(texels) + " texels is beyond this GL's " +
                    "limit of " + std::to_string(maxTexels) + " (GL_MAX_TEXTURE_BUFFER_SIZE)",
                {}, ErrorKind::Input);
  }
  glCreateTextures(GL_TEXTURE_BUFFER, 1, &id_);
  glTextureBuffer(id_, internalFormat, buffer_->id());
  checkError("creating a buffer texture");
}

BufferTexture::~BufferTexture() {
  if (contextAlive() && id_) glDeleteTextures(1, &id_);
}

Buffer::Buffer(std::size_t bytes, const void* data, GLbitfield flags) : bytes_(bytes) {
  requireMemory(checkedSum(bytes, gpuBytesLive(), "GPU memory"),
                "a GPU buffer (" + formatBytes(bytes) + ", with the " +
                    formatBytes(gpuBytesLive()) + " of textures and buffers already held)");
  glCreateBuffers(1, &id_);
  glNamedBufferStorage(id_, static_cast<GLsizeiptr>(bytes), data, flags);
  checkError("allocating a buffer of " + std::to_string(bytes) + " bytes");
  account(bytes_, 0);
}
Buffer::~Buffer() {
  account(0, bytes_);
  if (contextAlive() && id_) glDeleteBuffers(1, &id_);
}
void Buffer::upload(std::size_t offset, std::size_t bytes, const void* data) {
  glNamedBufferSubData(id_, static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), data);
  checkError("uploading to a buffer");
}
void Buffer::download(std::size_t offset, std::size_t bytes, void* out) const {
  glGetNamedBufferSubData(id_, static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), out);
  checkError("reading a buffer back");
}

TimerQuery::TimerQuery(bool timestamps) : timestamps_(timestamps) {
  if (!timestamps_) return;
  glCreateQueries(GL_TIMESTAMP, 1, &id_);
  glCreateQueries(GL_TIMESTAMP, 1, &end_);
}
TimerQuery::~TimerQuery() {
  if (contextAlive() && id_) {
    glDeleteQueries(1, &id_);
    glDeleteQueries(1, &end_);
  }
}
void TimerQuery::begin() {
  if (timestamps_) glQueryCounter(id_, GL_TIMESTAMP);
  started_ = true;
}
void TimerQuery::end() {
  if (!started_) return;
  if (timestamps_) glQueryCounter(end_, GL_TIMESTAMP);
  glFinish();
  ended_ = true;
}
double TimerQuery::resultMs() {
  if (!ended_ || !timestamps_ || !contextAlive()) return -1.0;
  GLuint64 t0 = 0, t1 = 0;
  glGetQueryObjectui64v(id_, GL_QUERY_RESULT, &t0);
  glGetQueryObjectui64v(end_, GL_QUERY_RESULT, &t1);
  return t1 >= t0 ? static_cast<double>(t1 - t0) * 1e-6 : -1.0;
}

}  // namespace voxflow::gl
