#include "alcal/io/cell_file.hpp"

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"

using alcal::CellStamp;
using alcal::FileError;
using alcal::open_cell_file;
using alcal::seal_cell_file;

namespace {
const std::string kTable = "method,mode,rep\nrandom,pool,0\nrandom,pool,1\n";
const CellStamp kStamp{alcal::grid_identity("name = \"g\"\n"), "random_pool_b20_p300_r0"};

std::string cell_error(const std::string& bytes, const CellStamp& stamp = kStamp) {
  try {
    open_cell_file(bytes, stamp, "c.csv");
  } catch (const FileError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("a sealed cell file opens to its table, and only with its own stamp") {
  const std::string sealed = seal_cell_file(kTable, kStamp);
  CHECK(sealed.starts_with(kTable));
  CHECK(open_cell_file(sealed, kStamp, "c.csv") == kTable);
  CHECK(alcal::grid_identity("a") != alcal::grid_identity("b"));
  CHECK(alcal::grid_identity("a").size() == 16);
  CellStamp other_grid = kStamp, other_cell = kStamp, other_version = kStamp;
  other_grid.grid = alcal::grid_identity("name = \"h\"\n");
  other_cell.cell = "random_pool_b20_p300_r1";
  other_version.alcal = "0.0.1";
  CHECK(cell_error(sealed, other_grid).find("c.csv: belongs to another grid") == 0);
  CHECK(cell_error(sealed, other_cell) ==
        "c.csv: holds cell random_pool_b20_p300_r0, not random_pool_b20_p300_r1");
  CHECK(cell_error(seal_cell_file(kTable, other_version)) ==
        std::string("c.csv: written by alcal 0.0.1, not by this alcal ") + alcal::alcal_version() +
            " (results of another version are not merged)");
}

TEST_CASE("every flipped bit and every truncation of a cell file is detected") {
  const std::string sealed = seal_cell_file(kTable, kStamp);
  for (std::size_t i = 0; i < sealed.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = sealed;
      bad[i] = char(bad[i] ^ (1 << bit));
      CAPTURE(i);
      CAPTURE(bit);
      CHECK(cell_error(bad) != "no error");
    }
  for (std::size_t cut = 0; cut < sealed.size(); ++cut) {
    CAPTURE(cut);
    CHECK(cell_error(sealed.substr(0, cut)) != "no error");
  }
  CHECK(cell_error(kTable).find("no integrity line") != std::string::npos);  // an unsealed table
  CHECK(cell_error(sealed + sealed).find("checksum mismatch") !=
        std::string::npos);  // two cells in one file
  std::string flipped = sealed;
  flipped[20] ^= 4;
  CHECK(cell_error(flipped) == "c.csv: checksum mismatch: the file is corrupt");
}
