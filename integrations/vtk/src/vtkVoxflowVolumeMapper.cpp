#include "voxflow/vtk/vtkVoxflowVolumeMapper.h"

#include <cmath>
#include <sstream>

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include "voxflow/core/error.hpp"
#include "voxflow/vtk/host_raycaster.hpp"
#include "voxflow/vtk/image_data.hpp"

vtkStandardNewMacro(vtkVoxflowVolumeMapper)

    namespace {
  // VTK's colour and scalar opacity (per ScalarOpacityUnitDistance of world space) as a voxflow
  // transfer function over the volume's value range, with opacity per voxflow's reference length
  // (the smallest spacing): the same extinction, 1 - (1 - a)^(referenceLength / unitDistance).
  voxflow::TransferFunction transferFunctionFrom(vtkVolumeProperty * p, const voxflow::Volume& v) {
    vtkPiecewiseFunction* opacity = p->GetScalarOpacity(0);
    const bool gray = p->GetColorChannels(0) == 1;
    vtkColorTransferFunction* color = gray ? nullptr : p->GetRGBTransferFunction(0);
    vtkPiecewiseFunction* grayTf = gray ? p->GetGrayTransferFunction(0) : nullptr;
    const double unit = p->GetScalarOpacityUnitDistance(0);
    const double exponent = v.referenceLength() / (unit > 0 ? unit : 1.0);
    const voxflow::ValueRange range = v.valueRange();
    constexpr int kPoints = 512;
    std::vector<voxflow::TFPoint> points;
    points.reserve(kPoints);
    for (int i = 0; i < kPoints; ++i) {
      const double t = static_cast<double>(i) / (kPoints - 1);
      const double value = range.min + t * (range.max - range.min);
      double rgb[3] = {1, 1, 1};
      if (color) {
        color->GetColor(value, rgb);
      } else if (grayTf) {
        rgb[0] = rgb[1] = rgb[2] = grayTf->GetValue(value);
      }
      const double a = std::clamp(opacity ? opacity->GetValue(value) : 1.0, 0.0, 1.0);
      const double alpha = a >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a, exponent);
      points.push_back({t, glm::dvec4(std::clamp(rgb[0], 0.0, 1.0), std::clamp(rgb[1], 0.0, 1.0),
                                      std::clamp(rgb[2], 0.0, 1.0), alpha)});
    }
    return voxflow::TransferFunction(std::move(points));
  }

  glm::dmat4 toGlm(vtkMatrix4x4 * m) {
    glm::dmat4 out(1.0);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out[c][r] = m->GetElement(r, c);
    }
    return out;
  }

}  // namespace

vtkVoxflowVolumeMapper::vtkVoxflowVolumeMapper()
    : Raycaster(std::make_unique<voxflow::vtk::HostRaycaster>()) {
  this->Raycaster->setNumber("samplingRate", this->SamplingRate);
}

vtkVoxflowVolumeMapper::~vtkVoxflowVolumeMapper() = default;

void vtkVoxflowVolumeMapper::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Raycaster: " << this->GetRaycaster() << "\n";
  os << indent << "SamplingRate: " << this->SamplingRate << "\n";
  os << indent << "LastRenderTimeMs: " << this->GetLastRenderTimeMs() << "\n";
}

void vtkVoxflowVolumeMapper::SetRaycaster(const char* classIdentifier) {
  try {
    this->Raycaster->setRaycaster(classIdentifier ? classIdentifier : "OctreeRaycaster");
    this->PropertyTime = 0;  // the new caster needs the TF and shading again
    this->Modified();
  } catch (const std::exception& e) {
    if (this->SettingError.empty()) this->SettingError = e.what();
    vtkErrorMacro(<< e.what());
  }
}

const char* vtkVoxflowVolumeMapper::GetRaycaster() const {
  return this->Raycaster->raycaster().c_str();
}

void vtkVoxflowVolumeMapper::SetSamplingRate(double rate) {
  try {
    this->Raycaster->setNumber("samplingRate", rate);
    this->SamplingRate = rate;
    this->Modified();
  } catch (const std::exception& e) {
    if (this->SettingError.empty()) this->SettingError = e.what();
    vtkErrorMacro(<< e.what());
  }
}

void vtkVoxflowVolumeMapper::SetRaycasterProperty(const char* assignment) {
  try {
    this->Raycaster->setProperty(assignment ? assignment : "");
    this->Modified();
  } catch (const std::exception& e) {
    if (this->SettingError.empty()) this->SettingError = e.what();
    vtkErrorMacro(<< e.what());
  }
}

void vtkVoxflowVolumeMapper::SetVoxflowContext(std::shared_ptr<voxflow::gl::Context> context) {
  this->UserContext = context;
  auto caster = std::make_unique<voxflow::vtk::HostRaycaster>(std::move(context));
  caster->setRaycaster(this->Raycaster->raycaster());
  // Every setting so far (the sampling rate among them), as the old ray caster kept them.
  caster->apply(this->Raycaster->settings());
  this->Raycaster = std::move(caster);
  this->LastInput = nullptr;
  this->PropertyTime = 0;
}

double vtkVoxflowVolumeMapper::GetLastRenderTimeMs() const {
  return this->Raycaster->lastRenderMs();
}

double* vtkVoxflowVolumeMapper::GetBounds() {
  double* b = this->vtkVolumeMapper::GetBounds();
  vtkImageData* image = vtkImageData::SafeDownCast(this->GetInput());
  if (!image || !vtkMath::AreBoundsInitialized(b)) return b;
  double spacing[3];
  image->GetSpacing(spacing);
  const double* d = image->GetDirectionMatrix()->GetData();
  for (int r = 0; r < 3; ++r) {
    double half = 0;
    for (int c = 0; c < 3; ++c) half += 0.5 * std::abs(d[3 * r + c] * spacing[c]);
    this->Bounds[2 * r] = b[2 * r] - half;
    this->Bounds[2 * r + 1] = b[2 * r + 1] + half;
  }
  return this->Bounds;
}

void vtkVoxflowVolumeMapper::ReleaseGraphicsResources(vtkWindow*) {
  // VTK calls this when the renderer moves to another window (or the window goes): drop the
  // network's GL objects; an adopted context is adopted again at the next render.
  this->SetVoxflowContext(this->UserContext);
}

void vtkVoxflowVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol) {
  try {
    this->LastError.clear();
    this->RenderOrThrow(ren, vol);
  } catch (const std::exception& e) {
    this->LastError = e.what();
    vtkErrorMacro(<< "voxflow: " << e.what());
  }
}

void vtkVoxflowVolumeMapper::RenderOrThrow(vtkRenderer* ren, vtkVolume* vol) {
  if (this->GetInputAlgorithm()) this->GetInputAlgorithm()->Update();
  vtkImageData* input = vtkImageData::SafeDownCast(this->GetInput());
  if (!input) throw voxflow::Error("vtkVoxflowVolumeMapper renders vtkImageData input only");
  const bool newVolume = input != this->LastInput || input->GetMTime() > this->VolumeTime;
  if (newVolume) {
    this->Volume = voxflow::vtk::volumeFromImageData(
        input, 0,
        this->ArrayAccessMode == VTK_GET_ARRAY_BY_NAME && this->ArrayName[0] ? this->ArrayName
                                                                             : nullptr);
    const glm::dmat4 model = this->Volume->modelMatrix();
    for (int i = 0; i < 16; ++i) this->DataModel[i] = (&model[0][0])[i];
    this->LastInput = input;
    this->VolumeTime = input->GetMTime();
    this->Raycaster->setVolume(this->Volume);
  }
  glm::dmat4 dataModel;
  for (int i = 0; i < 16; ++i) (&dataModel[0][0])[i] = this->DataModel[i];
  this->Volume->setModelMatrix(toGlm(vol->GetMatrix()) * dataModel);

  vtkVolumeProperty* property = vol->GetProperty();
  if (newVolume || property->GetMTime() > this->PropertyTime) {
    this->Raycaster->setTransferFunction(transferFunctionFrom(property, *this->Volume));
    voxflow::vtk::HostRaycaster& c = *this->Raycaster;
    c.setFlag("shading", property->GetShade(0) != 0);
    c.setNumber("ambient", property->GetAmbient(0));
    c.setNumber("diffuse", property->GetDiffuse(0));
    c.setNumber("specular", property->GetSpecular(0));
    c.setNumber("shininess", std::max(1.0, property->GetSpecularPower(0)));
    c.setOption("volumeFilter", property->GetInterpolationType() == VTK_NEAREST_INTERPOLATION
                                    ? "nearest"
                                    : "linear");
    this->PropertyTime = property->GetMTime();
  }

  vtkCamera* cam = ren->GetActiveCamera();
  int width = 0, height = 0, x = 0, y = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x, &y);
  if (width < 1 || height < 1) return;
  const double aspect = static_cast<double>(width) / height;
  const double* wc = cam->GetWindowCenter();
  if (wc[0] != 0.0 || wc[1] != 0.0 || cam->GetUseOffAxisProjection()) {
    throw voxflow::Error(
        "off-axis VTK cameras (window centre, off-axis projection) are not "
        "supported by vtkVoxflowVolumeMapper");
  }
  voxflow::Camera camera;
  double v[3];
  cam->GetPosition(v);
  camera.lookFrom = {v[0], v[1], v[2]};
  cam->GetFocalPoint(v);
  camera.lookTo = {v[0], v[1], v[2]};
  cam->GetViewUp(v);
  camera.up = {v[0], v[1], v[2]};
  double range[2];
  cam->GetClippingRange(range);
  camera.nearPlane = range[0];
  camera.farPlane = range[1];
  if (cam->GetParallelProjection()) {
    camera.projection = voxflow::Projection::Orthographic;
    camera.orthoHeight = 2.0 * cam->GetParallelScale();
  } else {
    double fov = cam->GetViewAngle();
    if (cam->GetUseHorizontalViewAngle()) {
      fov = 2.0 * std::atan(std::tan(0.5 * fov * vtkMath::Pi() / 180.0) / aspect) * 180.0 /
            vtkMath::Pi();
    }
    camera.fovY = fov;
  }
  voxflow::vtk::HostRaycaster::View view;
  view.camera = camera;
  view.origin = {x, y};
  view.size = {width, height};
  this->Raycaster->render(view);
  this->TimeToDraw = this->Raycaster->lastRenderMs() / 1000.0;
}
