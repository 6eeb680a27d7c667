#pragma once
// Sealed cell files: the results table of one experiment cell followed by one integrity
// line, so that `merge` can tell a finished cell from a damaged or foreign one:
//
//   method,mode,...                       (the results table: header and rows)
//   ...
//   # alcal-cell 1 alcal=0.1.0 grid=3f2a9c0e7d1b4a55 cell=gsx_pool_b20_p300_r0 rows=3 fnv1a=...
//
// The line carries the cell format version, the alcal version that wrote the cell, the
// identity of the grid (a hash of its grid.toml), the cell's id, its row count and an
// FNV-1a 64 hash of every byte before "fnv1a=". FNV-1a changes its state bijectively
// with each byte, so every single-byte change (a flipped bit) is detected for certain;
// a file cut short loses its last line.
#include <string>

namespace alcal {

// The version of alcal that writes cell files (the project version).
const char* alcal_version();

// 16 hex digits identifying a grid by its exact text.
std::string grid_identity(const std::string& grid_toml_text);

// What a cell file must match to be merged.
struct CellStamp {
  std::string grid;  // grid_identity() of the experiment's grid.toml
  std::string cell;  // Cell::id()
  std::string alcal = alcal_version();
};

// `table` (header and rows, ending in a newline) followed by its integrity line.
std::string seal_cell_file(const std::string& table, const CellStamp& stamp);

// The table of a sealed cell file. Throws FileError naming `source` and what is wrong:
// truncated, corrupt (checksum), another cell format, another alcal version, another
// grid, another cell, a wrong row count.
std::string open_cell_file(const std::string& bytes, const CellStamp& expected,
                           const std::string& source);

}  // namespace alcal
