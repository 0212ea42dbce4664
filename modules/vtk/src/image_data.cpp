#include "voxflow/vtk/image_data.hpp"

#include "voxflow/io/stored_voxels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <vtkCallbackCommand.h>
#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkPointData.h>
#include <vtkShortArray.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::vtk {

namespace {

bool borrowedFormat(int vtkType, VoxelFormat& format) {
  switch (vtkType) {
    case VTK_UNSIGNED_CHAR:
      format = VoxelFormat::U8;
      return true;
    case VTK_UNSIGNED_SHORT:
      format = VoxelFormat::U16;
      return true;
    case VTK_SHORT:
      format = VoxelFormat::I16;
      return true;
    case VTK_FLOAT:
      format = VoxelFormat::F32;
      return true;
    default:
      return false;
  }
}

}  // namespace

std::shared_ptr<Volume> volumeFromImageData(vtkImageData* image, int component,
                                            const char* arrayName) {
  if (!image) throw Error("no vtkImageData given");
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 || image->GetNumberOfPoints() == 0) {
    throw Error("the vtkImageData has no points (empty extent)");
  }
  vtkDataArray* array =
      arrayName ? image->GetPointData()->GetArray(arrayName) : image->GetPointData()->GetScalars();
  if (!array) {
    throw Error(arrayName ? std::string("the vtkImageData has no point array '") + arrayName + "'"
                          : std::string("the vtkImageData has no point scalars"));
  }
  if (component < 0 || component >= array->GetNumberOfComponents()) {
    throw Error("component " + std::to_string(component) + " requested, but array '" +
                (array->GetName() ? array->GetName() : "scalars") + "' has " +
                std::to_string(array->GetNumberOfComponents()));
  }
  const glm::ivec3 size(dims[0], dims[1], dims[2]);
  VoxelFormat format = VoxelFormat::F32;
  std::shared_ptr<Volume> volume;
  if (array->GetNumberOfComponents() == 1 && array->HasStandardMemoryLayout() &&
      borrowedFormat(array->GetDataType(), format)) {
    array->Register(nullptr);
    std::shared_ptr<const void> keeper(array, [](vtkDataArray* a) { a->UnRegister(nullptr); });
    volume = std::make_shared<Volume>(
        size, format, static_cast<const std::byte*>(array->GetVoidPointer(0)), std::move(keeper));
  } else {
    const std::size_t n = checkedVoxelCount(glm::i64vec3(size), VoxelFormat::F32, "vtkImageData");
    std::vector<std::byte> bytes(n * sizeof(float));
    auto* out = reinterpret_cast<float*>(bytes.data());
    for (std::size_t i = 0; i < n; ++i) {
      out[i] = static_cast<float>(array->GetComponent(static_cast<vtkIdType>(i), component));
    }
    volume = std::make_shared<Volume>(size, VoxelFormat::F32, std::move(bytes));
  }
  double spacing[3], origin[3];
  image->GetSpacing(spacing);
  image->GetOrigin(origin);
  int extent[6];
  image->GetExtent(extent);
  glm::dvec3 s(std::abs(spacing[0]), std::abs(spacing[1]), std::abs(spacing[2]));
  volume->setSpacing(s);  // throws for zero or non-finite spacing
  const double* d = image->GetDirectionMatrix()->GetData();  // row-major
  glm::dmat4 model(1.0);
  for (int c = 0; c < 3; ++c) {
    // A negative spacing flips the axis: fold its sign into the direction.
    const double sign = spacing[c] < 0 ? -1.0 : 1.0;
    model[c] = glm::dvec4(sign * d[c], sign * d[3 + c], sign * d[6 + c], 0.0);
  }
  glm::dvec3 corner(origin[0], origin[1], origin[2]);
  for (int c = 0; c < 3; ++c) corner += glm::dvec3(model[c]) * ((extent[2 * c] - 0.5) * s[c]);
  model[3] = glm::dvec4(corner, 1.0);
  volume->setModelMatrix(model);
  volume->computeRanges();
  return volume;
}

std::shared_ptr<Volume> volumeFromImageData(vtkImageData* image, const io::ComponentChoice& choice,
                                            const char* arrayName) {
  if (!image) throw Error("no vtkImageData given");
  vtkDataArray* array =
      arrayName ? image->GetPointData()->GetArray(arrayName) : image->GetPointData()->GetScalars();
  const int n = array ? array->GetNumberOfComponents() : 1;
  using Kind = io::ComponentChoice::Kind;
  choice.requireFits(n);
  if (n == 1 || choice.kind == Kind::Index) {
    return volumeFromImageData(image, n == 1 ? 0 : choice.index, arrayName);
  }
  if (choice.kind == Kind::Colour) {
    // RGB(A) as colour (integers over their type's largest value, floats as [0, 1]); the
    // scalar is the alpha, or the luminance of RGB.
    const vtkIdType count = array->GetNumberOfTuples();
    requireMemory(static_cast<std::uint64_t>(count) * 8, "the colour of the array");
    const int type = array->GetDataType();
    const double full = type == VTK_FLOAT || type == VTK_DOUBLE ? 1.0 : array->GetDataTypeMax();
    std::vector<std::uint8_t> rgba(static_cast<std::size_t>(count) * 4, 255);
    auto luminance = vtkSmartPointer<vtkFloatArray>::New();
    if (n == 3) luminance->SetNumberOfTuples(count);
    for (vtkIdType i = 0; i < count; ++i) {
      double rgb[3];
      for (int k = 0; k < 3; ++k) {
        rgb[k] = array->GetComponent(i, k);
        rgba[static_cast<std::size_t>(i) * 4 + static_cast<std::size_t>(k)] =
            io::colourByte(rgb[k], full);
      }
      if (n == 3) luminance->SetValue(i, static_cast<float>(io::luminance(rgb[0], rgb[1], rgb[2])));
    }
    std::shared_ptr<Volume> volume;
    if (n == 4) {
      volume = volumeFromImageData(image, 3, arrayName);
    } else {
      auto copy = vtkSmartPointer<vtkImageData>::New();
      copy->CopyStructure(image);
      copy->GetPointData()->SetScalars(luminance);
      volume = volumeFromImageData(copy, 0, nullptr);
    }
    volume->setColour(std::move(rgba));
    return volume;
  }
  // The magnitude, as a float array on the same grid.
  const vtkIdType count = array->GetNumberOfTuples();
  requireMemory(static_cast<std::uint64_t>(count) * 4, "the magnitude of the array");
  auto magnitude = vtkSmartPointer<vtkFloatArray>::New();
  magnitude->SetNumberOfTuples(count);
  for (vtkIdType i = 0; i < count; ++i) {
    double sum = 0.0;
    for (int k = 0; k < n; ++k) sum += array->GetComponent(i, k) * array->GetComponent(i, k);
    magnitude->SetValue(i, static_cast<float>(std::sqrt(sum)));
  }
  auto copy = vtkSmartPointer<vtkImageData>::New();
  copy->CopyStructure(image);
  copy->GetPointData()->SetScalars(magnitude);
  return volumeFromImageData(copy, 0, nullptr);
}

vtkSmartPointer<vtkImageData> imageDataFromVolume(std::shared_ptr<const Volume> volume) {
  if (!volume) throw Error("no volume given");
  const glm::dmat4 m = volume->modelMatrix();
  glm::dvec3 axis[3];
  glm::dvec3 spacing = volume->spacing();
  for (int c = 0; c < 3; ++c) {
    const glm::dvec3 col(m[c]);
    const double len = glm::length(col);
    if (!(len > 0.0) || !std::isfinite(len)) throw Error("the volume's model matrix is singular");
    axis[c] = col / len;
    spacing[c] *= len;
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      if (std::abs(glm::dot(axis[a], axis[b])) > 1e-9) {
        throw Error("the volume's model matrix shears its axes; vtkImageData cannot express that");
      }
    }
  }
  auto image = vtkSmartPointer<vtkImageData>::New();
  const glm::ivec3 dims = volume->dimensions();
  image->SetDimensions(dims.x, dims.y, dims.z);
  image->SetSpacing(spacing.x, spacing.y, spacing.z);
  image->SetDirectionMatrix(axis[0].x, axis[1].x, axis[2].x, axis[0].y, axis[1].y, axis[2].y,
                            axis[0].z, axis[1].z, axis[2].z);
  glm::dvec3 origin(m[3]);
  for (int c = 0; c < 3; ++c) origin += axis[c] * (0.5 * spacing[c]);
  image->SetOrigin(origin.x, origin.y, origin.z);

  vtkSmartPointer<vtkDataArray> array;
  switch (volume->format()) {
    case VoxelFormat::U8:
      array = vtkSmartPointer<vtkUnsignedCharArray>::New();
      break;
    case VoxelFormat::U16:
      array = vtkSmartPointer<vtkUnsignedShortArray>::New();
      break;
    case VoxelFormat::I16:
      array = vtkSmartPointer<vtkShortArray>::New();
      break;
    case VoxelFormat::F32:
      array = vtkSmartPointer<vtkFloatArray>::New();
      break;
  }
  array->SetName("scalars");
  // save = 1: VTK never frees the voxels; the observer below releases the volume instead when
  // the array goes away.
  array->SetVoidArray(const_cast<std::byte*>(volume->data()),
                      static_cast<vtkIdType>(volume->voxelCount()), 1);
  auto release = vtkSmartPointer<vtkCallbackCommand>::New();
  release->SetClientData(new std::shared_ptr<const Volume>(std::move(volume)));
  release->SetClientDataDeleteCallback(
      [](void* p) { delete static_cast<std::shared_ptr<const Volume>*>(p); });
  array->AddObserver(vtkCommand::DeleteEvent, release);
  image->GetPointData()->SetScalars(array);
  return image;
}

}  // namespace voxflow::vtk
