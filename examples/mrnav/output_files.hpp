// Output files of the mrnav commands (output_files.cpp).
#pragma once

#include <string>

namespace mrnav::cli {

/// Creates `dir` if missing and makes sure this process can write in it, or throws ConfigError
/// naming `flag` (an unwritable output is bad input: exit status 2, before any work is done).
void require_writable_dir(const std::string& dir, const std::string& flag);
/// The same for an output file: not a directory, its directory created and writable.
void require_writable_file(const std::string& path, const std::string& flag);

/// Writes `text` to `path` atomically (temporary file + rename), so a reader never sees half a file.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace mrnav::cli
