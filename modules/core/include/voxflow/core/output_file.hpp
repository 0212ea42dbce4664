#pragma once
// The output rule (docs/user-guide.md, "Bad input and failed runs"): every file voxflow writes
// is either whole or absent, and an existing file is replaced only by a complete new one.
//
// A writer encodes into memory, then writeFileAtomically writes a temporary file in the target
// folder with checked writes, fsyncs it, renames it over the target and fsyncs the folder; on
// any failure it removes the temporary and keeps the old file. Temporaries are named
// ".NAME.voxflow-tmp.PID.N": a SIGINT/SIGTERM handler removes this process's, and the next
// run into a folder removes those a killed run (SIGKILL, power loss) left there.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

namespace voxflow {

// Throws an Output-kind voxflow::Error naming `file` (and why: "No space left on device").
void writeFileAtomically(const std::filesystem::path& file, const void* data, std::size_t size);
void writeFileAtomically(const std::filesystem::path& file, const std::string& bytes);

// For a library that writes only to a path (multi-page TIFF through OpenImageIO): `write(tmp)`
// writes the temporary, `verify(tmp)` reads it back and throws unless it is whole; then the
// same fsync and rename. On any failure the temporary goes and the old file stays.
void writeFileAtomicallyVia(const std::filesystem::path& file,
                            const std::function<void(const std::filesystem::path&)>& write,
                            const std::function<void(const std::filesystem::path&)>& verify);

// Checks that `file` could be created (its folder exists and is writable, it is not a folder),
// throwing an Output-kind voxflow::Error otherwise.
void checkWritable(const std::filesystem::path& file);

// Removes voxflow temporaries in `dir` whose process is gone and that are older than this
// process; returns how many. Done once per folder by writeFileAtomically.
int removeStaleTemporaries(const std::filesystem::path& dir);

// SIGINT and SIGTERM remove this process's temporaries, then end it as the signal would.
// Idempotent; the CLI calls it at start.
void installTemporaryFileCleanup();

}  // namespace voxflow
