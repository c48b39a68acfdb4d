// File helpers: atomic writes (temp file + rename) so a crash never leaves a
// half-written output, and whole-file reads with clear errors.
#pragma once
#include <string>

namespace higs {

// Writes `bytes` to `path` via a temporary file in the same folder and an
// atomic rename. Creates missing parent folders. Throws higs::Error.
void write_file_atomic(const std::string& path, const std::string& bytes);

// Reads a whole file; throws higs::Error naming the file when unreadable.
std::string read_file(const std::string& path);

// Creates a folder and its parents (no error when it exists).
void make_dirs(const std::string& path);

}  // namespace higs
