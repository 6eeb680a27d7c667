#pragma once
// Output files are never half-written: the content goes to a temporary file in
// the same directory, is flushed to disk (fsync) and renamed over the final name.
#include <string>
#include <string_view>

namespace alcal {

// Throws FileError naming `path` when the directory is not writable or the disk is full.
// The temporary file is named `path`.tmp.<host>.<pid>.
void write_file_atomically(const std::string& path, std::string_view content);

// Whether `path` is the temporary file of a writer that can no longer finish it: a dead
// process of this host, or (another host's) untouched for `stale_after_seconds`.
bool is_abandoned_temporary(const std::string& path, double stale_after_seconds);

// This machine's host name (part of temporary file names).
std::string this_host();

// strerror(err), said plainly for a full disk or quota: "the disk is full (...)".
std::string describe_errno(int err);

// The whole content of a file; throws FileError naming `path`.
std::string read_file(const std::string& path);

}  // namespace alcal
