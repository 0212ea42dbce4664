#pragma once
// Transfer functions as users author them (issue 17): a named colour map with an opacity
// ramp, a ParaView colour-map preset, or a label table; in normalised or data units. Each
// becomes an ordinary piecewise-linear TransferFunction (docs/user-guide.md, "Transfer
// functions").
#include <filesystem>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <glm/glm.hpp>

#include "voxflow/core/transfer_function.hpp"

namespace voxflow {

// The named colour maps: matplotlib's perceptual maps (viridis, magma, inferno, plasma,
// cividis; their published 256-entry tables), ParaView's default diverging map coolToWarm
// (Moreland's Msh interpolation between its published end colours), and grayscale.
const std::vector<std::string>& colormapNames();
// The colour of map `name` at t in [0, 1] (linear between the table's entries); throws
// voxflow::Error naming the maps for an unknown name.
glm::dvec3 colormapColor(const std::string& name, double t);

// Moreland's diverging interpolation (Msh space, "Diverging Color Maps for Scientific
// Visualization", 2009) between two sRGB colours, at t in [0, 1].
glm::dvec3 divergingColor(const glm::dvec3& from, const glm::dvec3& to, double t);

// The map form of a `transferFunction` value:
//   {colormap: NAME | preset: FILE [presetName: NAME] | labels: FILE,
//    range: [a, b], opacity: [[x, alpha], ...] | alpha, units: normalised | data}
// FILE is relative to `baseDir`. Throws voxflow::Error (or std::runtime_error for a malformed
// node) naming what is wrong.
TransferFunction authoredTransferFunction(const YAML::Node& spec,
                                          const std::filesystem::path& baseDir);

// A ParaView colour-map preset (the JSON ParaView exports: one object or a list of them, with
// "RGBPoints" [x, r, g, b, ...], "ColorSpace" and optionally "Points" [x, opacity, mid, sharp,
// ...]); `name` picks one of a list (empty: the only or first one). Colours on the preset's
// x rescaled to [0, 1], as ParaView rescales a preset to the data range.
struct ColorPoints {
  std::vector<double> x;
  std::vector<glm::dvec3> rgb;
  std::vector<double> opacityX, opacity;  // empty when the preset has none
};
ColorPoints readParaViewPreset(const std::filesystem::path& file, const std::string& name);

// A label table: FreeSurfer's colour LUT ("index name R G B A", 0-255, A = 255 - opacity as
// FreeSurfer writes it) or ITK-SNAP's label description ("index R G B A visible mesh
// "name"", A in [0, 1]); '#' comments. Label 0 stays transparent unless the table gives it
// opacity. A step function in data units: each label's colour on [label - 0.5, label + 0.5].
TransferFunction readLabelTable(const std::filesystem::path& file, double opacityScale = 1.0);

}  // namespace voxflow
