#include "output/image_export.hpp"

#include <filesystem>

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
      overwrite("overwrite", "Overwrite", true, "Replace an existing file.") {
  addPort(image);
  addProperty(file);
  addProperty(overwrite);
}

void ImageExport::process(EvaluationContext& ctx) {
  auto img = image.require();
  if (file.get().empty()) throw Error("no output file is set", file.errorContext());
  if (!overwrite.get() && std::filesystem::exists(file.path())) {
    throw Error("'" + file.get() + "' exists and overwrite is off", file.errorContext(),
                ErrorKind::Output);
  }
  try {
    io::writeImage(*img, file.path());
  } catch (const Error& e) {
    throw e.nestedIn(file.errorContext());
  }
  if (ctx.log) ctx.log("wrote " + file.get());
}

}  // namespace voxflow
