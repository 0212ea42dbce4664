#pragma once
// A voxflow ray caster that draws into a host application's framebuffer (docs/vtk.md). The host
// has drawn its opaque geometry; render() reads that depth buffer, ends the rays there
// (EntryExitPoints.geometryDepth), runs the ray caster and blends its premultiplied image over
// the host's colour. No VTK type appears here: vtkVoxflowVolumeMapper drives it from VTK, and
// any other host with a current OpenGL 4.5 context can too. The GL state it changes is
// restored before render() returns.
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "voxflow/core/camera.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/network.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::gl {
class Context;
}

namespace voxflow::vtk {

class HostRaycaster {
 public:
  // `context`: the voxflow context that is (or will be made) current when rendering; null adopts
  // whatever context is current at the first render() (EGL or GLX, found through the loaders).
  explicit HostRaycaster(std::shared_ptr<gl::Context> context = nullptr);
  ~HostRaycaster();
  HostRaycaster(const HostRaycaster&) = delete;
  HostRaycaster& operator=(const HostRaycaster&) = delete;

  // "VolumeRaycaster" (brute force), "OctreeRaycaster" (default) or "BvhRaycaster"; the last two
  // get an ESSInfoGenerator. Rebuilds the network (the volume and settings stay).
  void setRaycaster(const std::string& classIdentifier);
  const std::string& raycaster() const { return raycaster_; }
  void setVolume(std::shared_ptr<Volume> volume);
  void setTransferFunction(const TransferFunction& tf);
  // Settings of the ray caster, kept across setRaycaster() where the new caster has the
  // property. Typed, for code (a number goes to a float or int property as it is, no text round
  // trip; a flag to a bool property; an option's name to an option property):
  void setNumber(const std::string& property, double value);
  void setFlag(const std::string& property, bool value);
  void setOption(const std::string& property, const std::string& option);
  // ...and "property=value" in workspace syntax (e.g. "samplingRate=2"), for users' text.
  void setProperty(const std::string& assignment);

  // One setting as made; the last one per property is kept, in order.
  struct Setting {
    std::string property;
    std::variant<double, bool, std::string> value;  // number, flag, option name or YAML text
    bool text = false;                              // value is YAML text (setProperty)
  };
  const std::vector<Setting>& settings() const { return settings_; }
  // Makes `settings` (another HostRaycaster's) on this one.
  void apply(const std::vector<Setting>& settings);

  struct View {
    Camera camera;
    glm::ivec2 origin{0};  // the viewport in the host's framebuffer, pixels
    glm::ivec2 size{0};
    bool useHostDepth = true;  // end rays at the host's depth buffer
  };
  // Renders into the framebuffer bound for drawing. Throws voxflow::Error (no volume, no GL 4.5,
  // bad settings).
  void render(const View& view);

  // What the last render() cost (wall time of the network evaluation, the depth read and the
  // composite) and which processors ran.
  double lastRenderMs() const { return lastRenderMs_; }
  const EvaluationRecord& lastRecord() const { return lastRecord_; }
  Network& network() { return *network_; }

 private:
  void build();
  struct Gpu;
  std::shared_ptr<gl::Context> context_;
  std::unique_ptr<EvaluationContext> evaluation_;
  std::unique_ptr<Network> network_;
  std::unique_ptr<Gpu> gpu_;
  std::string raycaster_ = "OctreeRaycaster";
  void applyTo(Network& network, const Setting& setting) const;
  void remember(Setting setting);
  std::vector<Setting> settings_;
  std::shared_ptr<Volume> volume_;
  TransferFunction tf_;
  bool tfSet_ = false;
  double lastRenderMs_ = 0;
  EvaluationRecord lastRecord_;
};

}  // namespace voxflow::vtk
