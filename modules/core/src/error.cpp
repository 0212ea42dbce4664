#include "voxflow/core/error.hpp"

namespace voxflow {

void ErrorContext::fillFrom(const ErrorContext& outer) {
  if (file.empty()) {
    file = outer.file;
    if (line == 0) line = outer.line;
  } else if (line == 0 && file == outer.file) {
    line = outer.line;
  }
  if (processor.empty()) processor = outer.processor;
  if (property.empty()) property = outer.property;
}

Error::Error(std::string message, ErrorContext context, ErrorKind kind)
    : std::runtime_error(format(message, context)),
      message_(std::move(message)),
      context_(std::move(context)),
      kind_(kind) {}

Error Error::withContext(const ErrorContext& outer) const {
  ErrorContext merged = context_;
  merged.fillFrom(outer);
  return Error(message_, merged, kind_);
}

Error Error::nestedIn(const ErrorContext& outer) const {
  ErrorContext merged = outer;
  merged.fillFrom(context_);
  // Keep the inner file in the message when it differs from the outer one.
  if (!context_.file.empty() && context_.file != outer.file && !outer.file.empty()) {
    ErrorContext inner;
    inner.file = context_.file;
    inner.line = context_.line;
    merged.file = outer.file;
    merged.line = outer.line;
    return Error(format(message_, inner), merged, kind_);
  }
  return Error(message_, merged, kind_);
}

std::string Error::format(const std::string& message, const ErrorContext& c) {
  std::string out;
  if (!c.file.empty()) {
    out += c.file;
    if (c.line > 0) out += ":" + std::to_string(c.line);
    out += ": ";
  }
  if (!c.processor.empty()) {
    out += "processor '" + c.processor + "'";
    out += c.property.empty() ? ": " : ", ";
  }
  if (!c.property.empty()) out += "property '" + c.property + "': ";
  return out + message;
}

}  // namespace voxflow
