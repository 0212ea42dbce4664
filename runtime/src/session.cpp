#include "voxflow/runtime/session.hpp"

#include "output/image_export.hpp"
#include "register_processors.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {

std::unique_ptr<EvaluationContext> makeEvaluationContext(SessionOptions options) {
  auto ctx = std::make_unique<EvaluationContext>();
  const gl::Backend backend = gl::backendFromString(options.backend);  // a bad name throws here
  ctx->provide<gl::Context>([backend, made = std::move(options.onGlContext)] {
    auto context = gl::Context::create(backend);
    if (made) made(context->description());
    return context;
  });
  ctx->provide<gl::ShaderCache>([] { return std::make_shared<gl::ShaderCache>(); });
  if (options.log) ctx->log = std::move(options.log);
  return ctx;
}

Session::Session(SessionOptions options) {
  registerBuiltinProcessors();
  context_ = makeEvaluationContext(std::move(options));
}

Session::~Session() = default;

std::unique_ptr<Network> Session::load(const std::filesystem::path& workspace) const {
  return loadWorkspace(workspace);
}

void Session::set(Network& net, const std::string& assignment) {
  applyPropertyAssignment(net, assignment);
}

EvaluationRecord Session::run(Network& net) {
  std::vector<const Processor*> exports;
  for (const auto& p : net.processors()) {
    if (dynamic_cast<const ImageExport*>(p.get())) exports.push_back(p.get());
  }
  if (exports.empty()) throw Error("the network has no ImageExport, so a run would write nothing");
  return Evaluator(net).evaluate(*context_, exports);
}

std::shared_ptr<const Image> Session::image(Network& net, const std::string& outport) {
  const auto dot = outport.find('.');
  const Processor* p = dot == std::string::npos ? nullptr : net.find(outport.substr(0, dot));
  const Outport* port = p ? p->outport(outport.substr(dot + 1)) : nullptr;
  if (!port) {
    throw Error("no outport '" + outport + "' in the network (expected processor.outport)");
  }
  if (port->dataType() != typeid(Image)) {
    throw Error("outport '" + outport + "' carries " + port->dataTypeName() + ", not an image");
  }
  Evaluator(net).evaluate(*context_, {p});
  auto image = std::static_pointer_cast<const Image>(port->rawData());
  if (!image) throw Error("outport '" + outport + "' produced no image");
  return image;
}

std::string Session::glDescription() {
  return context_->get<gl::Context>().description();
}

}  // namespace voxflow
