// `ibrac tf`: the transfer-function presets. `tf list` names them (as `--tf list` does), and
// `tf show NAME` prints one as a .tf file (docs/transfer-functions.md) to start an own from:
// `ibrac tf show mri-brain > mine.tf`, edit, `--tf mine.tf`.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/cli_scene_options.h"
#include "cli/command.h"
#include "volume/transfer_function.h"

namespace ibrac::cli {
namespace {

Status run_tf_show(const std::string& name) {
  if (name == "auto")
    return invalid_argument(
        "tf show: 'auto' is derived from each data set's histogram and has no fixed points; "
        "name a preset (" +
        TransferFunction::preset_list() + ")");
  StatusOr<TransferFunction> tf = TransferFunction::preset(name);
  if (!tf.ok())
    return invalid_argument("tf show: no preset named '" + name +
                            "' (presets: " + TransferFunction::preset_list() + ")");
  std::printf("# %s\n%s", TransferFunction::preset_description(name).c_str(),
              tf->to_text().c_str());
  return Status::Ok();
}

const bool registered = register_command(
    {45, [](CLI::App& app) -> std::function<int()> {
       CLI::App* sub = app.add_subcommand(
           "tf", "Transfer-function presets: list them, or print one as a .tf file.");
       sub->require_subcommand(1);
       CLI::App* list = sub->add_subcommand("list", "Print the preset names, one per line.");
       auto name = std::make_shared<std::string>();
       CLI::App* show = sub->add_subcommand(
           "show", wrap_help("Print a preset as a .tf file (docs/transfer-functions.md), which "
                             "--tf FILE reads back to the same rendering."));
       show->add_option("name", *name, "The preset.")->required();
       return [list, show, name] {
         if (list->parsed()) {
           print_tf_presets();
           return kExitOk;
         }
         // The only error is a name that is no preset: a bad command line.
         if (show->parsed()) return report(run_tf_show(*name), kExitUsage);
         return kExitUsage;
       };
     }});

}  // namespace
}  // namespace ibrac::cli
