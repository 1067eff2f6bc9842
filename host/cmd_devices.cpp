// `coabstract devices [--json]`: list the Vulkan devices the engine can use.
#include "commands.h"

namespace coab::host {

void addDevicesCommand(CLI::App& app, Action& run) {
  CLI::App* cmd = app.add_subcommand("devices", "List Vulkan compute devices");
  (void)cmd;
  (void)run;
}

}  // namespace coab::host
