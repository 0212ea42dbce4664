#include "voxflow/io/world_frame.hpp"

#include <cmath>

#include <map>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"

namespace voxflow::io {

namespace {

// The signs that take each frame's axes to RAS: LPS's +x is left, +y posterior.
glm::dvec3 toRasSigns(AnatomicalFrame f) {
  switch (f) {
    case AnatomicalFrame::LPS:
      return {-1.0, -1.0, 1.0};
    case AnatomicalFrame::LAS:
      return {-1.0, 1.0, 1.0};
    case AnatomicalFrame::None:
    case AnatomicalFrame::RAS:
      break;
  }
  return glm::dvec3(1.0);
}

}  // namespace

void placeVoxelCentres(Volume& volume, const glm::dmat4& a, const ErrorContext& context) {
  // Index -> world is A i + o for voxel centres; voxflow's model places the box corner, its
  // columns the unit axis directions, the spacings their lengths.
  glm::dvec3 spacing;
  glm::dmat4 model(1.0);
  for (int i = 0; i < 3; ++i) {
    spacing[i] = glm::length(glm::dvec3(a[i]));
    if (!(spacing[i] > 0.0) || !std::isfinite(spacing[i]) || !std::isfinite(a[3][i])) {
      throw Error("the orientation matrix has a zero or invalid axis", context);
    }
    model[i] = glm::dvec4(glm::dvec3(a[i]) / spacing[i], 0.0);
  }
  volume.setSpacing(spacing);
  model[3] = glm::dvec4(
      glm::dvec3(a[3]) - 0.5 * (glm::dvec3(a[0]) + glm::dvec3(a[1]) + glm::dvec3(a[2])), 1.0);
  volume.setModelMatrix(model);
}

void toVoxflowWorld(Volume& volume) {
  SourceDescription& source = volume.mutableSource();
  if (source.convertedToVoxflowWorld) return;
  source.convertedToVoxflowWorld = true;
  const glm::dvec3 signs = toRasSigns(source.frame);
  if (signs == glm::dvec3(1.0)) return;
  glm::dmat4 mirror(1.0);
  for (int i = 0; i < 3; ++i) mirror[i][i] = signs[i];
  volume.setModelMatrix(mirror * volume.modelMatrix());
  source.notes.push_back("geometry converted from " + toString(source.frame) +
                         " to voxflow's RAS world");
}

AnatomicalFrame nrrdSpaceFrame(const std::string& space) {
  // The NRRD format's `space` values (teem's nrrd/format.html), long and short forms.
  static const std::map<std::string, AnatomicalFrame> spaces = {
      {"right-anterior-superior", AnatomicalFrame::RAS},
      {"ras", AnatomicalFrame::RAS},
      {"left-anterior-superior", AnatomicalFrame::LAS},
      {"las", AnatomicalFrame::LAS},
      {"left-posterior-superior", AnatomicalFrame::LPS},
      {"lps", AnatomicalFrame::LPS},
      {"right-anterior-superior-time", AnatomicalFrame::RAS},
      {"rast", AnatomicalFrame::RAS},
      {"left-anterior-superior-time", AnatomicalFrame::LAS},
      {"last", AnatomicalFrame::LAS},
      {"left-posterior-superior-time", AnatomicalFrame::LPS},
      {"lpst", AnatomicalFrame::LPS},
      {"scanner-xyz", AnatomicalFrame::None},
      {"scanner-xyz-time", AnatomicalFrame::None},
      {"3d-right-handed", AnatomicalFrame::None},
      {"3d-left-handed", AnatomicalFrame::None},
      {"3d-right-handed-time", AnatomicalFrame::None},
      {"3d-left-handed-time", AnatomicalFrame::None}};
  const auto it = spaces.find(detail::lower(space));
  if (it == spaces.end()) {
    throw Error("unknown NRRD space " + quoteExcerpt(space) +
                " (NRRD defines right-anterior-superior, left-anterior-superior, "
                "left-posterior-superior, scanner-xyz, 3D-right-handed, 3D-left-handed, their "
                "-time forms and the abbreviations RAS, LAS, LPS)");
  }
  return it->second;
}

}  // namespace voxflow::io
