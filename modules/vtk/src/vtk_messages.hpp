#pragma once
// Collects the messages a VTK algorithm reports, so they become one exception instead of text
// on VTK's output window (private to modules/vtk).
#include <string>

#include <vtkCommand.h>

namespace voxflow::vtk::detail {

class MessageCollector : public vtkCommand {
 public:
  static MessageCollector* New() { return new MessageCollector; }
  void Execute(vtkObject*, unsigned long event, void* data) override {
    if (!data) return;
    std::string text = static_cast<const char*>(data);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    // VTK prefixes "ERROR: In file, line N\nvtkClass (0x...): "; keep the last line.
    if (const auto nl = text.rfind('\n'); nl != std::string::npos) text = text.substr(nl + 1);
    if (const auto colon = text.find("): "); colon != std::string::npos) {
      text = text.substr(colon + 3);
    }
    std::string& into = event == vtkCommand::ErrorEvent ? errors : warnings;
    into += (into.empty() ? "" : "; ") + text;
  }
  std::string errors;
  std::string warnings;
};

}  // namespace voxflow::vtk::detail
