#pragma once
// A VTK volume mapper that renders with a voxflow ray caster inside VTK's OpenGL context
// (docs/vtk.md). Drop it in where a vtkGPUVolumeRayCastMapper would go: it takes vtkImageData
// point scalars (borrowed, not copied), the vtkVolume's matrix and vtkVolumeProperty (colour,
// scalar opacity per unit distance, shading, interpolation), VTK's active camera and viewport,
// and ends its rays at the depth of the opaque geometry VTK drew before it, so outlines, axes and
// surfaces inside the volume composite correctly. Needs an OpenGL 4.5 core context; renders
// without multisampling (it reads VTK's depth buffer).
#include <memory>
#include <string>

#include <vtkVolumeMapper.h>

namespace voxflow {
class Volume;
namespace gl {
class Context;
}
namespace vtk {
class HostRaycaster;
}
}  // namespace voxflow

class vtkVoxflowVolumeMapper : public vtkVolumeMapper {
 public:
  static vtkVoxflowVolumeMapper* New();
  vtkTypeMacro(vtkVoxflowVolumeMapper, vtkVolumeMapper) void PrintSelf(ostream& os,
                                                                       vtkIndent indent) override;

  // The voxflow ray caster: "OctreeRaycaster" (default; skips empty space), "BvhRaycaster"
  // (clustered BVH; best on thin, sparse structures) or "VolumeRaycaster" (brute force).
  void SetRaycaster(const char* classIdentifier);
  const char* GetRaycaster() const;
  // Samples per voxel (the smallest spacing), the ray caster's samplingRate; default 1.
  void SetSamplingRate(double rate);
  double GetSamplingRate() const { return this->SamplingRate; }
  // Any other ray-caster property in workspace syntax, e.g. "ertThreshold=1".
  void SetRaycasterProperty(const char* assignment);
  // The voxflow context that is current when VTK renders (an application that made the context
  // itself, apps/vtk-embed); without one the mapper adopts VTK's current context.
  void SetVoxflowContext(std::shared_ptr<voxflow::gl::Context> context);

  // Wall time of the last Render() in milliseconds, and the error (empty when all worked): the
  // first failed setting (SetRaycaster, SetSamplingRate, SetRaycasterProperty) since the last
  // ClearLastError() - a later setting that works does not hide it - else the last Render()'s.
  double GetLastRenderTimeMs() const;
  const char* GetLastError() const {
    return (this->SettingError.empty() ? this->LastError : this->SettingError).c_str();
  }
  void ClearLastError() {
    this->SettingError.clear();
    this->LastError.clear();
  }

  // The voxflow side (its network holds the ray caster "raycaster"), for statistics and tests.
  voxflow::vtk::HostRaycaster& GetHostRaycaster() { return *this->Raycaster; }

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  // The box of the voxels (half a voxel beyond the first and last point), which is what is drawn.
  double* GetBounds() override;
  void GetBounds(double bounds[6]) override { this->vtkVolumeMapper::GetBounds(bounds); }
  void ReleaseGraphicsResources(vtkWindow* window) override;

 protected:
  vtkVoxflowVolumeMapper();
  ~vtkVoxflowVolumeMapper() override;

 private:
  vtkVoxflowVolumeMapper(const vtkVoxflowVolumeMapper&) = delete;
  void operator=(const vtkVoxflowVolumeMapper&) = delete;
  void RenderOrThrow(vtkRenderer* ren, vtkVolume* vol);

  std::unique_ptr<voxflow::vtk::HostRaycaster> Raycaster;
  std::shared_ptr<voxflow::gl::Context> UserContext;
  std::shared_ptr<voxflow::Volume> Volume;
  double DataModel[16] = {};  // the volume's model matrix before the prop's, column-major
  vtkDataObject* LastInput = nullptr;
  vtkMTimeType VolumeTime = 0;
  vtkMTimeType PropertyTime = 0;
  double SamplingRate = 1.0;
  std::string LastError;     // the last Render()'s
  std::string SettingError;  // the first failed setting since ClearLastError()
};
