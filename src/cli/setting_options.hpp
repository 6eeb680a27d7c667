#pragma once
// The command-line options of the settings table (io/settings_table.hpp): one option per
// row with a flag, its type, check, help and default from the row.
#include <CLI/CLI.hpp>
#include <deque>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "alcal/io/settings_table.hpp"

namespace alcal::cli {

class SettingOptions {
 public:
  // Adds the options in table order; before[flag] runs just before that flag's option is
  // added (for a command's own options, so --help keeps one order). With `only`, just the
  // rows of those flags (a command that takes a part of the settings).
  explicit SettingOptions(CLI::App* app,
                          const std::map<std::string, std::function<void()>>& before = {},
                          const std::set<std::string>& only = {});
  // The defaults with every option given applied; throws ConfigError naming the flag.
  RunSettings settings() const;
  CLI::Option* option(const std::string& flag) const;

 private:
  using Value =
      std::variant<int, long, std::uint64_t, double, bool, std::string, std::vector<long>>;
  std::vector<std::pair<const SettingRow*, CLI::Option*>> options_;
  std::deque<Value> values_;  // bound to the options: a deque never moves its elements
};

// validate(c), a library error about a field rethrown naming the flag that sets it.
void validate_naming_flags(const CalibrationConfig& c);
// The same for the selection part of c alone (`alcal select`).
void validate_selection_naming_flags(const CalibrationConfig& c);

}  // namespace alcal::cli
