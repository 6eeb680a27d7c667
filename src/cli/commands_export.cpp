// alcal export: a trained model in a form other toolchains build (a C99 header).
#include <fmt/core.h>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/export/c_header.hpp"
#include "alcal/model/model.hpp"
#include "cli_common.hpp"

namespace alcal::cli {

void register_export_commands(CLI::App& app, std::vector<Command>& out) {
  auto* c = app.add_subcommand(
      "export", "Write a trained model as source code for another target (a C99 header)");
  struct Opts {
    std::string model, format, out, prefix = "alcal_model";
  };
  auto o = std::make_shared<Opts>();
  c->add_option("--model", o->model, "model file (.alm)")->required()->check(CLI::ExistingFile);
  c->add_option("--format", o->format,
                "c: one self-contained C99 header (float32, no heap, only <math.h>)")
      ->required();
  c->add_option("--out", o->out, "output file (e.g. arm_model.h)")->required();
  c->add_option("--prefix", o->prefix,
                "C identifier naming the header's symbols (<prefix>_predict)")
      ->capture_default_str();
  out.push_back({c, [=] {
                   if (o->format != "c")
                     throw ConfigError("--format: unknown format '" + o->format + "' (known: c)");
                   const Model model = load_model(o->model);
                   std::string header;
                   try {
                     header = export_c_header(model, {.prefix = o->prefix});
                   } catch (const ConfigError& e) {
                     throw ConfigError(o->model + ": " + e.what());
                   }
                   write_file_atomically(o->out, header);
                   fmt::print("wrote {} ({} bytes; {}_predict)\n", o->out, header.size(),
                              o->prefix);
                   return 0;
                 }});
}

}  // namespace alcal::cli
