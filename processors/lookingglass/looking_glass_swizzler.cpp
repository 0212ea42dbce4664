#include "lookingglass/looking_glass_swizzler.hpp"

#include <chrono>
#include <cstdio>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {

namespace {

// The device option besides the presets (the option list is the preset table's, so a string).
constexpr const char* kCalibrationFileDevice = "file";

std::vector<OptionProperty::Option> deviceOptions() {
  std::vector<OptionProperty::Option> o;
  for (const auto& p : lookingglass::devicePresets()) o.push_back({p.id, p.name});
  o.push_back(
      {kCalibrationFileDevice, "the calibration in calibrationFile (a panel's own visual.json)"});
  return o;
}

using Override = LookingGlassSwizzler::Override;
std::vector<EnumProperty<Override>::Choice> overrideOptions() {
  return {{Override::Calibration, "calibration", "as the calibration says"},
          {Override::On, "on", "on"},
          {Override::Off, "off", "off"}};
}

bool overridden(const EnumProperty<Override>& p, bool calibrated) {
  return p.value() == Override::Calibration ? calibrated : p.value() == Override::On;
}

}  // namespace

const ProcessorInfo& LookingGlassSwizzler::processorInfo() {
  static const ProcessorInfo info{
      "LookingGlassSwizzler",
      "Looking Glass Swizzler",
      "output",
      "Interleaves a quilt of views into the native image of a Looking Glass panel, on the GPU: "
      "for each sub-pixel the lens phase (from the panel's pitch, slope and center) picks the "
      "view whose tile it shows (the nearest, or the two neighbours blended). The calibration "
      "is a built-in preset (nominal values for each panel type) or the panel's own "
      "visual.json; invView and the flips can be overridden. A quilt whose views were rendered "
      "with another aspect than the display's is fitted, black outside. Gen3 panels' sub-pixel "
      "cells are used when the calibration has them. `voxflow calibration` prints the derived "
      "values.",
      false,
      false};
  return info;
}

LookingGlassSwizzler::LookingGlassSwizzler()
    : device("device", "Device", deviceOptions(), "portrait",
             "The panel: a preset, or 'file' for calibrationFile."),
      calibrationFile("calibrationFile", "Calibration file", FilePathProperty::Mode::Input,
                      {".json"}, "A panel's visual.json (device: file)."),
      views(
          "views", "Views",
          {{ViewBlend::Nearest, "nearest", "the view under each sub-pixel (the classic behaviour)"},
           {ViewBlend::Blend, "blend", "the two neighbouring views blended by the lens phase"}},
          ViewBlend::Nearest, "How a sub-pixel between two views is coloured."),
      invView("invView", "Invert views", overrideOptions(), Override::Calibration,
              "View order: view v shown where N-1-v would be when on."),
      flipImageX("flipImageX", "Flip X", overrideOptions(), Override::Calibration,
                 "Mirror the image horizontally (and the lens tilt)."),
      flipImageY("flipImageY", "Flip Y", overrideOptions(), Override::Calibration,
                 "Mirror the image vertically."),
      flipSubp("flipSubp", "Flip sub-pixels", overrideOptions(), Override::Calibration,
               "BGR instead of RGB sub-pixel order."),
      quiltAspect("quiltAspect", "Quilt aspect", 0.0, 0.0, 100.0,
                  "The aspect the views were rendered with; 0: the quilt's tile width / height."),
      sampling("sampling", "Quilt sampling",
               {{Sampling::Linear, "linear", "bilinear within the tile"},
                {Sampling::Nearest, "nearest", "the nearest quilt pixel"}},
               Sampling::Linear, "How a view's tile is read."),
      outputFormat("outputFormat", "Output format",
                   {{Format::RGBA8, "rgba8", "8 bits per channel, as a panel shows"},
                    {Format::RGBA32F, "rgba32f", "32-bit float per channel"}},
                   Format::RGBA8, "Storage of the panel image.") {
  addPort(quilt);
  addPort(panel);
  for (Property* p : std::initializer_list<Property*>{&device, &calibrationFile, &views, &invView,
                                                      &flipImageX, &flipImageY, &flipSubp,
                                                      &quiltAspect, &sampling, &outputFormat}) {
    addProperty(*p);
  }
}

lookingglass::Calibration LookingGlassSwizzler::calibration() {
  lookingglass::Calibration c;
  if (device.get() == kCalibrationFileDevice) {
    if (calibrationFile.get().empty()) {
      throw Error("device is 'file' but calibrationFile is not set",
                  calibrationFile.errorContext());
    }
    if (fileRead_ != calibrationFile.get()) {
      try {
        fileCalibration_ = lookingglass::readCalibration(calibrationFile.path());
      } catch (const Error& e) {
        throw e.nestedIn(calibrationFile.errorContext());
      }
      fileRead_ = calibrationFile.get();
    }
    c = fileCalibration_;
  } else {
    c = lookingglass::devicePreset(device.get()).calibration;
  }
  c.invView = overridden(invView, c.invView);
  c.flipImageX = overridden(flipImageX, c.flipImageX);
  c.flipImageY = overridden(flipImageY, c.flipImageY);
  c.flipSubp = overridden(flipSubp, c.flipSubp);
  return c;
}

void LookingGlassSwizzler::process(EvaluationContext& ctx) {
  auto img = quilt.require();
  const auto& layout = img->viewLayout();
  if (!layout || glm::any(glm::lessThan(layout->tiles, glm::ivec2(1))) ||
      glm::any(glm::greaterThan(layout->tiles * layout->tileSize, img->size()))) {
    throw Error(
        "the quilt does not say how its views are tiled; render it with "
        "MultiViewEntryExitPoints or read it with QuiltSource");
  }
  const lookingglass::Calibration cal = calibration();
  const lookingglass::DerivedUniforms u = lookingglass::deriveUniforms(cal);
  const double aspect = quiltAspect.get() > 0.0 ? quiltAspect.get() : layout->aspect();

  auto& glctx = ctx.get<gl::Context>();
  glctx.makeCurrent();
  // The panel's size comes from the device or its calibration file, the quilt's from upstream:
  // name them when the GL cannot hold them.
  withErrorContext(device.get() == kCalibrationFileDevice ? calibrationFile.errorContext()
                                                          : device.errorContext(),
                   [&] {
                     gl::checkTextureLimits(GL_TEXTURE_2D, {cal.screenW, cal.screenH, 1});
                   });
  try {
    gl::checkTextureLimits(GL_TEXTURE_2D, {img->size(), 1});
  } catch (const Error& e) {
    throw Error("the quilt: " + e.message());
  }
  const bool rgba8 = outputFormat.value() == Format::RGBA8;
  auto program = ctx.get<gl::ShaderCache>().compute(
      "looking_glass_swizzler.comp", {{"OUTPUT_FORMAT", rgba8 ? "rgba8" : "rgba32f"}});
  auto out = std::make_shared<gl::Texture>(GL_TEXTURE_2D, rgba8 ? GL_RGBA8 : GL_RGBA32F,
                                           glm::ivec3(cal.screenW, cal.screenH, 1), GL_LINEAR);
  const gl::Program& p = *program;
  p.set("tiles", layout->tiles);
  p.set("quiltSize", img->size());
  p.set("tileSize", layout->tileSize);
  p.set("quiltAspect", static_cast<float>(aspect));
  p.set("displayAspect", static_cast<float>(u.displayAspect));
  glProgramUniform1d(p.id(), p.location("pitchU"), u.pitchU);
  glProgramUniform1d(p.id(), p.location("tiltU"), u.tiltU);
  glProgramUniform1d(p.id(), p.location("subp"), u.subp);
  glProgramUniform1d(p.id(), p.location("centerU"), u.centerU);
  p.set("invView", cal.invView ? 1 : 0);
  p.set("ri", u.ri);
  p.set("bi", u.bi);
  p.set("flipX", cal.flipImageX ? 1 : 0);
  p.set("flipY", cal.flipImageY ? 1 : 0);
  p.set("blendViews", views.value() == ViewBlend::Blend ? 1 : 0);
  p.set("nearestSampling", sampling.value() == Sampling::Nearest ? 1 : 0);
  const std::size_t cells = std::min<std::size_t>(cal.subpixelCells.size(), 8);
  p.set("cellCount", static_cast<int>(cells));
  p.set("cellPattern", cal.cellPatternMode);
  std::vector<glm::vec2> offsets(24, glm::vec2(0.0f));
  for (std::size_t c = 0; c < cells; ++c) {
    offsets[c * 3 + 0] = glm::vec2(cal.subpixelCells[c].red);
    offsets[c * 3 + 1] = glm::vec2(cal.subpixelCells[c].green);
    offsets[c * 3 + 2] = glm::vec2(cal.subpixelCells[c].blue);
  }
  glProgramUniform2fv(p.id(), p.location("cellOffsets"), 24, &offsets[0].x);
  // Timed: the interleaving itself, not the upload of a quilt that came from the CPU (one the
  // ray casters made is on the GPU already) nor the shader's first compilation.
  gl::imageTexture(*img)->bind(gl::binding::TEX_QUILT);
  p.set("quilt", 0);
  out->bindImage(gl::binding::IMG_OUTPUT, GL_WRITE_ONLY);
  glFinish();
  const auto t0 = std::chrono::steady_clock::now();
  p.dispatchCovering(glm::ivec3(cal.screenW, cal.screenH, 1), glm::ivec3(8, 8, 1));
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT |
                  GL_TEXTURE_UPDATE_BARRIER_BIT);
  glFinish();
  lastMs_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  panel.setData(gl::imageFromTexture(out, rgba8 ? PixelFormat::RGBA8 : PixelFormat::RGBA32F));
  if (ctx.log) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "Looking Glass: %dx%d quilt of %dx%d views -> %dx%d panel (%s) in %.1f ms",
                  img->size().x, img->size().y, layout->tiles.x, layout->tiles.y, cal.screenW,
                  cal.screenH, device.get().c_str(), lastMs_);
    ctx.log(buf);
  }
}

}  // namespace voxflow
