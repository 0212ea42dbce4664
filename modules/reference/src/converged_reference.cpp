#include "voxflow/reference/converged_reference.hpp"

#include <cstdio>
#include <limits>
#include <sstream>

#include "voxflow/core/error.hpp"
#include "voxflow/reference/image_metrics.hpp"
#include "voxflow/reference/reference_renderer.hpp"

namespace voxflow::reference {

ConvergedReference renderConvergedReference(const RenderDescription& scene,
                                            const ConvergenceOptions& opt) {
  if (!(opt.startRate > 0.0) || !(opt.maxRate >= opt.startRate) || !(opt.tolerance >= 0.0)) {
    throw Error("reference convergence needs 0 < start rate <= cap and a tolerance >= 0");
  }
  ReferenceOptions ro;
  ro.classification = opt.classification;
  ro.refinement = opt.refinement;
  auto render = [&](double rate) {
    if (opt.onRate) opt.onRate(rate);
    ro.samplingRate = rate;
    return renderReferenceImage(scene, ro);
  };
  ConvergedReference r;
  r.rate = opt.startRate;
  r.image = render(r.rate);
  while (r.rate * 2.0 <= opt.maxRate) {
    auto finer = render(r.rate * 2.0);
    r.errorEstimate = compareImages(*finer, *r.image).maxAbs;
    r.image = std::move(finer);
    r.rate *= 2.0;
    if (r.errorEstimate <= opt.tolerance) {
      r.converged = true;
      return r;
    }
  }
  if (r.rate == opt.startRate) {
    // A cap that allows no second image: the error is unknown.
    r.errorEstimate = std::numeric_limits<double>::infinity();
  }
  return r;
}

namespace {
void hex(std::ostream& k, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%a,", v);
  k << buf;
}
void camera(std::ostream& k, const Camera& c) {
  k << static_cast<int>(c.projection) << ":";
  for (double v :
       {c.lookFrom.x, c.lookFrom.y, c.lookFrom.z, c.lookTo.x, c.lookTo.y, c.lookTo.z, c.up.x,
        c.up.y, c.up.z, c.fovY, c.orthoHeight, c.nearPlane, c.farPlane, c.shift.x, c.shift.y}) {
    hex(k, v);
  }
  k << ";";
}
}  // namespace

std::string referenceKey(const RenderDescription& d, const std::string& options) {
  std::ostringstream k;
  k << "volume ";
  if (d.volume) {
    const Volume& v = *d.volume;
    k << v.identity() << " ";
    for (int i = 0; i < 3; ++i) hex(k, v.spacing()[i]);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) hex(k, v.modelMatrix()[c][r]);
    }
    hex(k, v.valueRange().min);
    hex(k, v.valueRange().max);
  }
  k << " tf ";
  for (const TFPoint& p : d.transferFunction.points()) {
    hex(k, p.value);
    for (int c = 0; c < 4; ++c) hex(k, p.color[c]);
  }
  k << " camera ";
  camera(k, d.camera);
  k << " views ";
  if (d.views) {
    k << d.views->tiles.x << "x" << d.views->tiles.y << "," << d.views->tileSize.x << "x"
      << d.views->tileSize.y << ":";
    for (const Camera& c : d.views->cameras) camera(k, c);
  }
  k << " image " << d.imageSize.x << "x" << d.imageSize.y << " background ";
  for (int c = 0; c < 4; ++c) hex(k, d.background[c]);
  k << " shading " << d.shading.enabled << ":";
  for (double v : {d.shading.ambient, d.shading.diffuse, d.shading.specular, d.shading.shininess}) {
    hex(k, v);
  }
  k << " nearest " << d.nearestSampling << " options " << options;
  return k.str();
}

std::string referenceKey(const RenderDescription& scene, const ConvergenceOptions& o) {
  std::ostringstream k;
  hex(k, o.startRate);
  hex(k, o.tolerance);
  hex(k, o.maxRate);
  k << static_cast<int>(o.classification) << ":" << o.refinement.maxChords << ":";
  hex(k, o.refinement.tolerance);
  return referenceKey(scene, k.str());
}

}  // namespace voxflow::reference
