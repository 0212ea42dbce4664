#pragma once
namespace voxflow {
// Adds every built-in processor to ProcessorRegistry::instance() (idempotent).
void registerBuiltinProcessors();
}  // namespace voxflow
