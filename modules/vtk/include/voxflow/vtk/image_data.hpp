#pragma once
// Conversion between vtkImageData and voxflow volumes (docs/vtk.md). VTK stores point data: the
// first point (the origin) is a voxel centre, and the direction matrix orients the grid; voxflow
// places its box's corner half a voxel before that centre. Both directions keep the geometry
// exact: converting there and back gives the same world positions.
#include <memory>

#include <vtkSmartPointer.h>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

class vtkImageData;

namespace voxflow::vtk {

// The point scalars (or the named point array) of `image` as a volume. One-component unsigned
// char, unsigned short, short and float arrays are borrowed without copying (the volume keeps a
// reference to the array); other types and components are converted to f32. Throws
// voxflow::Error for images without point scalars, empty extents or non-positive spacing.
std::shared_ptr<Volume> volumeFromImageData(vtkImageData* image, int component = 0,
                                            const char* arrayName = nullptr);

// The same for a file's array of any number of components: `choice` picks one component or
// their magnitude (f32); a Scalar choice with several components is an error naming the count.
std::shared_ptr<Volume> volumeFromImageData(vtkImageData* image, const io::ComponentChoice& choice,
                                            const char* arrayName = nullptr);

// `volume` as vtkImageData whose scalars point at the volume's voxels (no copy; the array keeps
// the volume alive). The model matrix's rotation becomes the direction matrix; any scale in it is
// folded into the spacing. Throws voxflow::Error for a sheared model matrix, which VTK's grid
// cannot express.
vtkSmartPointer<vtkImageData> imageDataFromVolume(std::shared_ptr<const Volume> volume);

}  // namespace voxflow::vtk
