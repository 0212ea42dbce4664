#pragma once
// One exception type for every user-facing failure. It carries the context a user needs to
// find the cause (file, line, processor, property) and formats it into one message.
#include <optional>
#include <stdexcept>
#include <string>

namespace voxflow {

struct ErrorContext {
  std::string file;       // workspace or data file concerned
  int line = 0;           // 1-based line in `file`, 0 when unknown
  std::string processor;  // processor identifier in the network
  std::string property;   // property identifier on that processor

  // Fills the fields that are still empty from `outer` (inner context wins).
  void fillFrom(const ErrorContext& outer);
};

// The context "this file" (and line), for readers' errors.
inline ErrorContext fileContext(const std::string& file, int line = 0) {
  ErrorContext c;
  c.file = file;
  c.line = line;
  return c;
}

enum class ErrorKind {
  Input,     // bad workspace, bad data, bad value: exit code 1
  Usage,     // bad command line: exit code 2
  Backend,   // no GL backend, GL failure: exit code 3
  Output,    // output cannot be written: exit code 4
  Resource,  // more memory than the budget (--max-memory): exit code 6
};

class Error : public std::runtime_error {
 public:
  explicit Error(std::string message, ErrorContext context = {}, ErrorKind kind = ErrorKind::Input);

  const std::string& message() const { return message_; }
  const ErrorContext& context() const { return context_; }
  ErrorKind kind() const { return kind_; }

  // An error that already says where it happened, elsewhere (another rank's failure in a
  // distributed run): withContext and nestedIn leave it as it is, so the local processor or
  // property it passes through is not named as its place.
  static Error fromElsewhere(std::string message, ErrorKind kind = ErrorKind::Input);
  bool fromElsewhere() const { return elsewhere_; }

  // A copy with missing context fields filled from `outer`.
  Error withContext(const ErrorContext& outer) const;
  // An error whose message is this whole error (its own context included) and whose context is
  // `outer`: "ws.vfw:7: processor 's', property 'file': data.raw: holds 10 bytes but ...".
  Error nestedIn(const ErrorContext& outer) const;

 private:
  static std::string format(const std::string& message, const ErrorContext& context);
  std::string message_;
  ErrorContext context_;
  ErrorKind kind_;
  bool elsewhere_ = false;
};

// `text` for an error message: quoted, non-printable bytes escaped (\xNN), at most `maxChars`
// characters of it ("..." after), so a binary file or a huge value never floods the terminal.
std::string quoteExcerpt(const std::string& text, std::size_t maxChars = 60);

// Runs `fn`, re-throwing any voxflow::Error with `context` added where fields are missing and
// turning other std::exceptions into voxflow::Error with that context.
template <class Fn>
decltype(auto) withErrorContext(const ErrorContext& context, Fn&& fn) {
  try {
    return fn();
  } catch (const Error& e) {
    throw e.withContext(context);
  } catch (const std::exception& e) {
    throw Error(e.what(), context);
  }
}

}  // namespace voxflow
