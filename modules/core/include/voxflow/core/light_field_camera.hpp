#pragma once
// A light-field camera (docs/conventions.md §5): cols x rows views derived from a centre camera.
// View v = row * cols + col, view 0 at the bottom left, columns left to right, rows bottom to top
// (the Looking Glass quilt order). The views' eyes are spread over a baseline on the plane
// through the centre eye (evenly in angle from the focal point by default, or along the line), all
// look along the centre's direction (never toe-in), and each frustum is sheared (Camera::shift) so
// that all views share one window on the focal plane: a point on that plane lands on the same pixel
// in every view.
#include <string>

#include "voxflow/core/camera.hpp"

namespace voxflow {

enum class Parallax {
  Horizontal,  // all views on one horizontal line, left to right in view order
  Full,        // columns spread along `right`, rows along `up`
};

enum class ViewSpread {
  Baseline,  // `baseline`: world distance between the outermost eyes
  ViewCone,  // `viewCone`: the angle the outermost eyes subtend at the focal point
};

enum class EyeSpacing {
  Angle,     // evenly in angle seen from the focal point (HoloPlay, VTK, Looking Glass's tools)
  Baseline,  // evenly along the baseline
};

struct LightFieldCamera {
  Camera centre;  // perspective; its lookTo is the focal point unless focalDistance > 0
  int cols = 1;
  int rows = 1;
  Parallax parallax = Parallax::Horizontal;
  ViewSpread spread = ViewSpread::ViewCone;
  double baseline = 0.1;     // world units (ViewSpread::Baseline)
  double viewCone = 35.0;    // degrees (ViewSpread::ViewCone)
  double focalDistance = 0;  // world units from the eye along the view direction; 0: to lookTo
  EyeSpacing eyeSpacing = EyeSpacing::Angle;  // the outermost eyes are where `spread` says

  bool operator==(const LightFieldCamera&) const = default;

  int viewCount() const { return cols * rows; }
  // Throws voxflow::Error: cols or rows outside [1, 256], a non-perspective or invalid centre,
  // a non-positive or non-finite spread or focal distance, a view cone of 180 degrees or more.
  void validate() const;
  double focalPlaneDistance() const;
  // World distance between the outermost eyes along each spread axis.
  double baselineWorld() const;
  // The eye offset of view v in the centre camera's (right, up) frame.
  glm::dvec2 eyeOffset(int v) const;
  // The camera of view v: the centre moved by eyeOffset(v), same direction, sheared frustum.
  Camera view(int v) const;
};

Parallax parallaxFromString(const std::string& s);
ViewSpread viewSpreadFromString(const std::string& s);
EyeSpacing eyeSpacingFromString(const std::string& s);

}  // namespace voxflow
