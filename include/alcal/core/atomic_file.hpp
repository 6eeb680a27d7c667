#pragma once
// Output files are never half-written: the content goes to a temporary file in
// the same directory, is flushed to disk (fsync) and renamed over the final name.
#include <string>
#include <string_view>

namespace alcal {

// Throws FileError naming `path` when the directory is not writable or the disk is full.
void write_file_atomically(const std::string& path, std::string_view content);

// The whole content of a file; throws FileError naming `path`.
std::string read_file(const std::string& path);

}  // namespace alcal
