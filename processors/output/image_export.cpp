#include "output/image_export.hpp"

#include "voxflow/distributed/distributed_render.hpp"

#include <filesystem>

#include "voxflow/lookingglass/calibration.hpp"

#include "voxflow/core/evaluator.hpp"
#include "voxflow/io/image_io.hpp"

namespace voxflow {

const ProcessorInfo& ImageExport::processorInfo() {
  static const ProcessorInfo info{
      "ImageExport",
      "Image Export",
      "output",
      "Writes its input image to a file: PNG (8-bit, straight alpha), OpenEXR or TIFF (32-bit "
      "float, premultiplied alpha), chosen by the extension. The file is written to a temporary "
      "name and renamed into place, so a failure never leaves a partial file. Evaluation runs "
      "only the processors that feed an export.",
      true,
      false};
  return info;
}

ImageExport::ImageExport()
    : file("file", "File", FilePathProperty::Mode::Output, io::imageWriteExtensions(),
           "Output image, relative to the workspace (or the current folder with --set/-o)."),
      overwrite("overwrite", "Overwrite", true, "Replace an existing file."),
      quiltName("quiltName", "Quilt file name", true,
                "When the image is a quilt of several views and the file name has no _qs part, "
                "insert _qs{cols}x{rows}a{aspect} before the extension (the Looking Glass "
                "convention, which QuiltSource reads back).") {
  addPort(image);
  addProperty(file);
  addProperty(overwrite);
  addProperty(quiltName);
}

void ImageExport::process(EvaluationContext& ctx) {
  auto img = image.require();
  // Over ranks only the root holds the picture, so only it writes (docs/distributed.md).
  if (ctx.has<distributed::DistributedRender>() &&
      !ctx.get<distributed::DistributedRender>().isRoot()) {
    return;
  }
  if (file.get().empty()) throw Error("no output file is set", file.errorContext());
  std::filesystem::path target = file.path();
  const auto& layout = img->viewLayout();
  if (quiltName.get() && layout && layout->viewCount() > 1 &&
      !lookingglass::parseQuiltName(target.filename().string())) {
    target.replace_filename(
        target.stem().string() +
        lookingglass::quiltSuffix(layout->tiles.x, layout->tiles.y, layout->aspect()) +
        target.extension().string());
  }
  if (!overwrite.get() && std::filesystem::exists(target)) {
    throw Error("'" + target.string() + "' exists and overwrite is off", file.errorContext(),
                ErrorKind::Output);
  }
  try {
    io::writeImage(*img, target);
  } catch (const Error& e) {
    throw e.nestedIn(file.errorContext());
  }
  written_ = target;
  if (ctx.log) ctx.log("wrote " + target.string());
}

}  // namespace voxflow
