#pragma once
// alcal report, and --report on identify, eval and calibrate: the HTML report and its JSON.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "alcal/io/calibration_report.hpp"
#include "cli_common.hpp"

namespace alcal::cli {

// --report FILE.html.
void add_report_option(CLI::App* c, std::string& path);

// Stamps `in` with the command line, the date and the machine, writes `path` (HTML) and
// <stem>.json atomically and says where they are.
void write_report(const std::string& path, ReportInputs in);

void register_report_command(CLI::App& app, std::vector<Command>& out);

}  // namespace alcal::cli
