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

Error Error::fromElsewhere(std::string message, ErrorKind kind) {
  Error e(std::move(message), {}, kind);
  e.elsewhere_ = true;
  return e;
}

Error Error::withContext(const ErrorContext& outer) const {
  if (elsewhere_) return *this;
  ErrorContext merged = context_;
  merged.fillFrom(outer);
  return Error(message_, merged, kind_);
}

Error Error::nestedIn(const ErrorContext& outer) const {
  if (elsewhere_) return *this;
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

std::string quoteExcerpt(const std::string& text, std::size_t maxChars) {
  static const char* hex = "0123456789abcdef";
  std::string out = "'";
  std::size_t shown = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (shown >= maxChars) {
      out += "...' (" + std::to_string(text.size()) + " bytes)";
      return out;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\' && c != '\'') {
      out.push_back(static_cast<char>(c));
    } else {
      out += "\\x";
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
    ++shown;
  }
  return out + "'";
}

}  // namespace voxflow
