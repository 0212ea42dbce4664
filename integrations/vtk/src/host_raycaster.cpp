#include "voxflow/vtk/host_raycaster.hpp"

#include <cmath>
#include "voxflow/gl/bindings.hpp"

#include <dlfcn.h>

#include <chrono>

#include "register_processors.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/registry.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"
#include "voxflow/gl/state_guard.hpp"

namespace voxflow::vtk {

namespace {

// The host's data enters and leaves the network through these (not in the registry: they only
// make sense inside a program).
class HostVolume : public Processor {
 public:
  HostVolume() { addPort(volume); }
  const ProcessorInfo& info() const override {
    static const ProcessorInfo i{"HostVolume", "Host volume",
                                 "host",       "The volume a host application hands over.",
                                 false,        false};
    return i;
  }
  void process(EvaluationContext&) override { volume.setData(data); }
  DataOutport<Volume> volume{"volume", "The host's volume."};
  std::shared_ptr<Volume> data;
};

class HostDepth : public Processor {
 public:
  HostDepth() { addPort(image); }
  const ProcessorInfo& info() const override {
    static const ProcessorInfo i{"HostDepth", "Host depth", "host", "The host framebuffer's depth.",
                                 false,       false};
    return i;
  }
  void process(EvaluationContext&) override { image.setData(data); }
  DataOutport<Image> image{"image", "Depth of the host's opaque geometry."};
  std::shared_ptr<Image> data;
};

class HostSink : public Processor {
 public:
  HostSink() { addPort(image); }
  const ProcessorInfo& info() const override {
    static const ProcessorInfo i{
        "HostSink", "Host sink", "host", "Hands the rendering back to the host.", true, false};
    return i;
  }
  void process(EvaluationContext&) override {}
  DataInport<Image> image{"image", "The ray caster's image."};
};

// The loader of the context the host made current: EGL if an EGL context is current, else GLX.
gl::GetProcAddressFn currentContextLoader(std::string& platform) {
  using CurrentFn = void* (*)();
  if (auto current = reinterpret_cast<CurrentFn>(dlsym(RTLD_DEFAULT, "eglGetCurrentContext"));
      current && current()) {
    platform = "EGL";
    return reinterpret_cast<gl::GetProcAddressFn>(dlsym(RTLD_DEFAULT, "eglGetProcAddress"));
  }
  if (auto current = reinterpret_cast<CurrentFn>(dlsym(RTLD_DEFAULT, "glXGetCurrentContext"));
      current && current()) {
    platform = "GLX";
    return reinterpret_cast<gl::GetProcAddressFn>(dlsym(RTLD_DEFAULT, "glXGetProcAddressARB"));
  }
  throw Error("no current EGL or GLX context to render into", {}, ErrorKind::Backend);
}

}  // namespace

struct HostRaycaster::Gpu {
  GLuint vao = 0;
  std::weak_ptr<gl::ContextToken> token;
  ~Gpu() {
    if (vao && !token.expired()) glDeleteVertexArrays(1, &vao);
  }
};

HostRaycaster::HostRaycaster(std::shared_ptr<gl::Context> context)
    : context_(std::move(context)), evaluation_(std::make_unique<EvaluationContext>()) {
  registerBuiltinProcessors();
  evaluation_->provide<gl::ShaderCache>([] { return std::make_shared<gl::ShaderCache>(); });
  build();
}

HostRaycaster::~HostRaycaster() = default;

void HostRaycaster::build() {
  auto net = std::make_unique<Network>();
  auto& reg = ProcessorRegistry::instance();
  net->add("volume", std::make_unique<HostVolume>());
  net->add("depth", std::make_unique<HostDepth>());
  net->add("eep", reg.create("EntryExitPoints"));
  Processor& caster = net->add("raycaster", reg.create(raycaster_));
  net->add("sink", std::make_unique<HostSink>());
  net->connect("volume.volume", "eep.volume");
  net->connect("depth.image", "eep.geometryDepth");
  net->connect("volume.volume", "raycaster.volume");
  net->connect("eep.entry", "raycaster.entry");
  net->connect("eep.exit", "raycaster.exit");
  net->connect("raycaster.image", "sink.image");
  if (caster.inport("brickInfo")) {
    net->add("ess", reg.create("ESSInfoGenerator"));
    net->connect("volume.volume", "ess.volume");
    net->connect("ess.brickInfo", "raycaster.brickInfo");
    net->link("raycaster.transferFunction", "ess.transferFunction");
    net->link("raycaster.transferFunctionResolution", "ess.transferFunctionResolution");
  }
  net->link("eep.camera", "raycaster.camera");
  // The host's colour shows through: transparent background, premultiplied float output.
  applyPropertyAssignment(*net, "raycaster.background=[0, 0, 0, 0]");
  applyPropertyAssignment(*net, "raycaster.outputFormat=rgba32f");
  for (const Setting& setting : settings_) {
    if (caster.property(setting.property)) applyTo(*net, setting);
  }
  if (tfSet_) {
    static_cast<TransferFunctionProperty&>(net->property("raycaster.transferFunction")).set(tf_);
  }
  static_cast<HostVolume&>(net->get("volume")).data = volume_;
  network_ = std::move(net);
}

void HostRaycaster::setRaycaster(const std::string& classIdentifier) {
  if (classIdentifier == raycaster_) return;
  const std::string previous = raycaster_;
  raycaster_ = classIdentifier;
  try {
    build();
  } catch (...) {
    raycaster_ = previous;
    throw;
  }
}

void HostRaycaster::setVolume(std::shared_ptr<Volume> volume) {
  volume_ = std::move(volume);
  auto& source = static_cast<HostVolume&>(network_->get("volume"));
  source.data = volume_;
  source.invalidate(InvalidationLevel::Output);
}

void HostRaycaster::setTransferFunction(const TransferFunction& tf) {
  tf_ = tf;
  tfSet_ = true;
  static_cast<TransferFunctionProperty&>(network_->property("raycaster.transferFunction")).set(tf);
}

void HostRaycaster::applyTo(Network& network, const Setting& setting) const {
  if (setting.text) {
    applyPropertyAssignment(
        network, "raycaster." + setting.property + "=" + std::get<std::string>(setting.value));
    return;
  }
  Property& p = network.property("raycaster." + setting.property);
  // The property and processor are added by the catch below.
  auto wrongType = [&](const char* what) {
    return Error(std::string("expected ") + what + " property, '" + setting.property + "' is " +
                     p.typeName(),
                 {}, ErrorKind::Usage);
  };
  try {
    if (const double* v = std::get_if<double>(&setting.value)) {
      if (auto* f = dynamic_cast<FloatProperty*>(&p)) {
        f->set(*v);
      } else if (auto* i = dynamic_cast<IntProperty*>(&p)) {
        if (!(std::nearbyint(*v) == *v) || std::abs(*v) > 2.0e9) {
          throw Error("an integer property, got " + std::to_string(*v));
        }
        i->set(static_cast<int>(*v));
      } else {
        throw wrongType("a number");
      }
    } else if (const bool* b = std::get_if<bool>(&setting.value)) {
      auto* f = dynamic_cast<BoolProperty*>(&p);
      if (!f) throw wrongType("a flag");
      f->set(*b);
    } else {
      auto* o = dynamic_cast<OptionProperty*>(&p);
      if (!o) throw wrongType("an option");
      o->set(std::get<std::string>(setting.value));
    }
  } catch (const Error& e) {
    ErrorContext c;
    c.processor = "raycaster";
    c.property = setting.property;
    throw e.withContext(c);
  }
}

void HostRaycaster::remember(Setting setting) {
  std::erase_if(settings_, [&](const Setting& s) { return s.property == setting.property; });
  settings_.push_back(std::move(setting));
}

void HostRaycaster::setNumber(const std::string& property, double value) {
  Setting s{property, value, false};
  applyTo(*network_, s);
  remember(std::move(s));
}

void HostRaycaster::setFlag(const std::string& property, bool value) {
  Setting s{property, value, false};
  applyTo(*network_, s);
  remember(std::move(s));
}

void HostRaycaster::setOption(const std::string& property, const std::string& option) {
  Setting s{property, option, false};
  applyTo(*network_, s);
  remember(std::move(s));
}

void HostRaycaster::setProperty(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw Error("expected property=value, got '" + assignment + "'", {}, ErrorKind::Usage);
  }
  Setting s{assignment.substr(0, eq), assignment.substr(eq + 1), true};
  applyTo(*network_, s);
  remember(std::move(s));
}

void HostRaycaster::apply(const std::vector<Setting>& settings) {
  for (const Setting& s : settings) {
    applyTo(*network_, s);
    remember(s);
  }
}

void HostRaycaster::render(const View& view) {
  const auto start = std::chrono::steady_clock::now();
  if (!volume_) throw Error("no volume to render");
  if (view.size.x < 1 || view.size.y < 1) return;
  if (!context_) {
    std::string platform;
    gl::GetProcAddressFn loader = currentContextLoader(platform);
    context_ = gl::Context::adopt(loader, platform + " context adopted from the host");
  }
  if (!evaluation_->isCreated<gl::Context>()) evaluation_->provideInstance(context_);
  context_->makeCurrent();

  gl::StateGuard guard;  // program, textures, images, buffers, framebuffers, viewport, VAO
  GLint drawFbo = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFbo);

  auto& depthSource = static_cast<HostDepth&>(network_->get("depth"));
  if (view.useHostDepth) {
    std::vector<float> depth(static_cast<std::size_t>(view.size.x) * view.size.y);
    while (glGetError() != GL_NO_ERROR) {
    }  // errors the host left are not ours
    glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(drawFbo));
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(view.origin.x, view.origin.y, view.size.x, view.size.y, GL_DEPTH_COMPONENT,
                 GL_FLOAT, depth.data());
    if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
      GLint samples = 0;
      glGetIntegerv(GL_SAMPLE_BUFFERS, &samples);
      throw Error("cannot read the host framebuffer's depth (GL error " + std::to_string(e) +
                      (samples ? "; it is multisampled: render with multisampling off" : "") + ")",
                  {}, ErrorKind::Backend);
    }
    auto image = std::make_shared<Image>(view.size, PixelFormat::RGBA8);
    image->setDepth(std::move(depth));
    depthSource.data = std::move(image);
  } else {
    depthSource.data = nullptr;
  }
  depthSource.invalidate(InvalidationLevel::Output);

  static_cast<CameraProperty&>(network_->property("eep.camera")).set(view.camera);
  static_cast<IntVec2Property&>(network_->property("eep.imageSize")).set(view.size);
  lastRecord_ = Evaluator(*network_).evaluate(*evaluation_);
  auto rendered = static_cast<HostSink&>(network_->get("sink")).image.data();
  if (!rendered) throw Error("the ray caster produced no image");
  auto texture = gl::imageTexture(*rendered);

  // Blend the premultiplied image over the host's colour, leaving its depth alone.
  if (!gpu_ || gpu_->token.expired()) {
    gpu_ = std::make_unique<Gpu>();
    glCreateVertexArrays(1, &gpu_->vao);
    gpu_->token = context_->token();
  }
  auto program = evaluation_->get<gl::ShaderCache>().get(
      {{GL_VERTEX_SHADER, "host_composite.vert"}, {GL_FRAGMENT_SHADER, "host_composite.frag"}});
  const GLboolean blend = glIsEnabled(GL_BLEND), depthTest = glIsEnabled(GL_DEPTH_TEST),
                  cull = glIsEnabled(GL_CULL_FACE);
  GLint srcRgb, dstRgb, srcAlpha, dstAlpha, eqRgb, eqAlpha;
  GLboolean depthMask;
  glGetIntegerv(GL_BLEND_SRC_RGB, &srcRgb);
  glGetIntegerv(GL_BLEND_DST_RGB, &dstRgb);
  glGetIntegerv(GL_BLEND_SRC_ALPHA, &srcAlpha);
  glGetIntegerv(GL_BLEND_DST_ALPHA, &dstAlpha);
  glGetIntegerv(GL_BLEND_EQUATION_RGB, &eqRgb);
  glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &eqAlpha);
  glGetBooleanv(GL_DEPTH_WRITEMASK, &depthMask);

  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(drawFbo));
  glViewport(view.origin.x, view.origin.y, view.size.x, view.size.y);
  program->use();
  program->set("viewportOrigin", view.origin);
  texture->bind(gl::binding::TEX_HOST_IMAGE);
  glBindSampler(0, 0);
  glBindVertexArray(gpu_->vao);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glDisable(GL_CULL_FACE);
  glDrawArrays(GL_TRIANGLES, 0, 3);

  auto enable = [](GLenum cap, GLboolean on) { on ? glEnable(cap) : glDisable(cap); };
  enable(GL_BLEND, blend);
  enable(GL_DEPTH_TEST, depthTest);
  enable(GL_CULL_FACE, cull);
  glBlendFuncSeparate(static_cast<GLenum>(srcRgb), static_cast<GLenum>(dstRgb),
                      static_cast<GLenum>(srcAlpha), static_cast<GLenum>(dstAlpha));
  glBlendEquationSeparate(static_cast<GLenum>(eqRgb), static_cast<GLenum>(eqAlpha));
  glDepthMask(depthMask);
  gl::checkError("compositing the volume into the host's framebuffer");
  lastRenderMs_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace voxflow::vtk
