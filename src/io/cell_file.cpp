#include "alcal/io/cell_file.hpp"

#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>

#include "alcal/core/error.hpp"
#include "alcal/version.hpp"

namespace alcal {

namespace {

constexpr const char* kPrefix = "# alcal-cell ";
constexpr int kFormat = 1;

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

std::string hex(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

long count_rows(const std::string& table) {
  long lines = 0;
  for (char c : table) lines += c == '\n';
  return lines - 1;  // the header
}

}  // namespace

const char* alcal_version() { return ALCAL_VERSION; }

std::string grid_identity(const std::string& text) { return hex(fnv1a(text)); }

std::string seal_cell_file(const std::string& table, const CellStamp& stamp) {
  std::string out = table + kPrefix + std::to_string(kFormat) + " alcal=" + stamp.alcal +
                    " grid=" + stamp.grid + " cell=" + stamp.cell +
                    " rows=" + std::to_string(count_rows(table)) + " fnv1a=";
  return out + hex(fnv1a(out)) + "\n";
}

std::string open_cell_file(const std::string& bytes, const CellStamp& expected,
                           const std::string& source) {
  auto fail = [&](const std::string& what) -> void { throw FileError(source + ": " + what); };
  const std::size_t last =
      bytes.size() >= 2 ? bytes.rfind('\n', bytes.size() - 2) : std::string::npos;
  const std::size_t start = last == std::string::npos ? 0 : last + 1;
  if (bytes.empty() || bytes.back() != '\n' ||
      bytes.compare(start, std::char_traits<char>::length(kPrefix), kPrefix) != 0)
    fail(
        "no integrity line at the end (the file is truncated, or was not written by alcal "
        "experiment)");
  const std::size_t sum_at = bytes.rfind(" fnv1a=");
  if (sum_at == std::string::npos || sum_at < start) fail("damaged integrity line");
  const std::size_t body_end = sum_at + 7;
  if (bytes.substr(body_end, bytes.size() - 1 - body_end) !=
      hex(fnv1a(std::string_view(bytes).substr(0, body_end))))
    fail("checksum mismatch: the file is corrupt");
  // The line is intact: read its fields.
  std::istringstream in(
      bytes.substr(start + std::char_traits<char>::length(kPrefix), sum_at - start));
  std::string format, word;
  in >> format;
  std::map<std::string, std::string> f;
  while (in >> word) {
    const auto eq = word.find('=');
    if (eq != std::string::npos) f[word.substr(0, eq)] = word.substr(eq + 1);
  }
  if (format != std::to_string(kFormat))
    fail("cell format " + format + " (this alcal reads format " + std::to_string(kFormat) + ")");
  if (f["alcal"] != expected.alcal)
    fail("written by alcal " + f["alcal"] + ", not by this alcal " + expected.alcal +
         " (results of another version are not merged)");
  if (f["grid"] != expected.grid)
    fail("belongs to another grid (grid identity " + f["grid"] +
         "; this directory's grid.toml is " + expected.grid + ")");
  if (f["cell"] != expected.cell) fail("holds cell " + f["cell"] + ", not " + expected.cell);
  std::string table = bytes.substr(0, start);
  if (f["rows"] != std::to_string(count_rows(table)))
    fail("row count " + f["rows"] + " does not match the table");
  return table;
}

}  // namespace alcal
