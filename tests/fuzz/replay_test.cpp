// Replays the fuzz corpora and every minimized crash input (tests/fuzz/regressions/)
// through the readers in the normal (and sanitized) test suite.
#include <doctest/doctest.h>

#include <filesystem>

#include "fuzz_inputs.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {
int replay(const std::string& target, bool (*input)(const std::string&)) {
  int parsed = 0;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(ALCAL_DATA_DIR) / ".." / "tests" / "fuzz" / kind / target;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      CAPTURE(e.path().string());
      parsed += input(
          alcal::test::read_text(e.path().string()));  // must not crash or throw anything else
    }
  }
  return parsed;
}
}  // namespace

TEST_CASE("the fuzz corpora and regression inputs parse or fail cleanly" *
          doctest::test_suite("fuzz")) {
  // Each corpus holds valid files, so some inputs must parse.
  CHECK(replay("csv", alcal::fuzz::csv_input) >= 2);
  CHECK(replay("robot", alcal::fuzz::robot_input) >= 2);
  CHECK(replay("grid", alcal::fuzz::grid_input) >= 3);
  CHECK(replay("model", alcal::fuzz::model_input) >= 2);
  CHECK(replay("scenario", alcal::fuzz::scenario_input) >= 2);
  CHECK(replay("cell", alcal::fuzz::cell_input) >= 2);
}
