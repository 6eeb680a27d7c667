#pragma once
// The one table of calibration settings. Each row maps one setting's command-line flag
// (`alcal calibrate`), its key in an experiment grid's base settings (io/experiment.hpp),
// the member of RunSettings it sets and reads, its help text and its checks. The CLI
// generates its options from the rows with a flag, the grid parser reads the rows with a
// key, and both turn a validation error of the library (a FieldError naming a struct
// field) into one naming the row's flag or key. Adding a setting is adding a row
// (docs/architecture.md, "Adding a setting").
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "alcal/calib/calibration.hpp"
#include "alcal/calib/preset.hpp"
#include "alcal/core/error.hpp"

namespace alcal {

// The DIRECT backend of a run with no optimizer setting (experiment/optimizer.hpp).
inline constexpr const char* kDefaultOptimizer = "direct";

// A calibration run's settings as users give them: a command line, a grid's base settings.
// Names stay strings only where they name something resolved later and elsewhere: the
// preset (with its overrides) and the DIRECT backend (the experiment layer knows them).
struct RunSettings {
  std::string preset = kDefaultPreset;
  PresetOverrides overrides;  // negative: the preset's value
  std::string optimizer = kDefaultOptimizer;
  CalibrationConfig config;  // everything else; its preset comes from the two above
};
// The run's CalibrationConfig with the named preset and its overrides applied (the
// minimizer is the caller's: experiment/optimizer.hpp). Throws ConfigError naming the preset.
CalibrationConfig calibration_config(const RunSettings& s);

// A row's check, at one boundary. Grid files read numbers as finite and >= 0 in any case.
struct SettingCheck {
  enum class Kind { None, AtLeast, Positive, Range };
  Kind kind = Kind::None;
  long long lo = 0, hi = 0;
  static SettingCheck none() { return {}; }
  static SettingCheck at_least(long long lo) { return {Kind::AtLeast, lo, 0}; }
  static SettingCheck positive() { return {Kind::Positive, 0, 0}; }
  static SettingCheck range(long long lo, long long hi) { return {Kind::Range, lo, hi}; }
};

// How a row reads and writes its member, by the value type at the boundaries.
template <class T>
struct SettingAccess {
  T (*get)(const RunSettings&);
  void (*set)(RunSettings&, const T&);  // may throw ConfigError (an unknown name)
};
using SettingAccessor =
    std::variant<SettingAccess<int>, SettingAccess<long>, SettingAccess<std::uint64_t>,
                 SettingAccess<double>, SettingAccess<bool>, SettingAccess<std::string>,
                 SettingAccess<std::vector<long>>>;

struct SettingRow {
  const char* flag;   // "--batch"; "" when only grids set it
  const char* key;    // grid key "repetitions"; "" when grids set it otherwise (an axis)
  const char* field;  // the field validate() names in its FieldError; "" when none
  const char* help;
  SettingAccessor access;
  SettingCheck cli, grid;    // the checks of the command line and of a grid file
  bool show_default = true;  // --help shows the default
};

// Every calibration setting, in the order of `alcal calibrate --help`.
const std::vector<SettingRow>& settings_table();

const SettingRow* setting_by_flag(const std::string& flag);
const SettingRow* setting_by_key(const std::string& key);
const SettingRow* setting_by_field(const std::string& field);

// A check's failure message for value v ("must be >= 1"), or "" when v passes. The CLI
// uses CLI11's own validators with the same bounds instead.
std::string check_failure(const SettingCheck& c, double v);

}  // namespace alcal
