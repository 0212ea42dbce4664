#pragma once
// voxflow's C++ entry point for programs that run workspaces (docs/cpp-api.md): a Session
// registers the built-in processors, makes the GL context on first use (EGL or OSMesa, as the
// CLI's --gl), keeps the shader cache, and loads, changes and evaluates networks.
//
//   voxflow::Session session;                       // GL backend: auto
//   auto net = session.load("workspaces/default.vfw");
//   voxflow::Session::set(*net, "raycaster.samplingRate=4");
//   auto image = session.image(*net, "raycaster.image");  // RGBA, float, bottom row first
//   session.run(*net);                               // or: write every ImageExport's file
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/network.hpp"

namespace voxflow {

struct SessionOptions {
  std::string backend = "auto";                 // "auto", "egl" or "osmesa" (as --gl)
  std::function<void(const std::string&)> log;  // the processors' notes; empty: none
  // Called with the GL context's description when it is made (the CLI prints it).
  std::function<void(const std::string&)> onGlContext;
};

// The evaluation context a Session runs in: the GL context of `options.backend` made on first
// use, the shader cache, the log. For programs that drive an Evaluator themselves (the CLI).
// Throws voxflow::Error (usage) for an unknown backend name.
std::unique_ptr<EvaluationContext> makeEvaluationContext(SessionOptions options);

class Session {
 public:
  explicit Session(SessionOptions options = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // A workspace file (docs/workspace-format.md); relative paths in it resolve against its
  // folder. Throws voxflow::Error with the file and line of what is wrong.
  std::unique_ptr<Network> load(const std::filesystem::path& workspace) const;
  // "processor.property=value" (the value in YAML, as `voxflow run --set` takes it).
  static void set(Network& net, const std::string& assignment);

  // Evaluates what the network's ImageExport processors need and writes their files (after
  // checking that each can be written); returns what ran and how long it took.
  EvaluationRecord run(Network& net);
  // Evaluates only what `outport` ("raycaster.image") needs and returns its image.
  std::shared_ptr<const Image> image(Network& net, const std::string& outport);

  // The GL context's description ("EGL 1.5, Mesa ... llvmpipe"), making it if needed.
  std::string glDescription();
  EvaluationContext& context() { return *context_; }

 private:
  std::unique_ptr<EvaluationContext> context_;
};

}  // namespace voxflow
