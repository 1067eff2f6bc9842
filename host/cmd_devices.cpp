// `coabstract devices [--json]`: list the Vulkan devices and say which one the engine would use.
//
// With --json the last line is one JSON object: {"devices": [{name, type, api_version, driver,
// driver_info, usable, reason}], "selected": name or null, "reason": why none (when none)}.
// Having no device is not an error (exit 0): the engine then runs its CPU paths.
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "coab/gpu/context.h"
#include "commands.h"

namespace coab::host {

namespace {

int runDevices(bool json) {
  Result<std::vector<gpu::DeviceInfo>> devices = gpu::listDevices();
  nlohmann::json out;
  out["devices"] = nlohmann::json::array();
  if (devices.ok()) {
    for (const gpu::DeviceInfo& d : devices.value()) {
      out["devices"].push_back({{"name", d.name},
                                {"type", std::string(gpu::deviceTypeName(d.type))},
                                {"api_version", gpu::apiVersionString(d.api_version)},
                                {"driver", d.driver_name},
                                {"driver_info", d.driver_info},
                                {"usable", d.usable},
                                {"reason", d.unusable_reason}});
    }
  }
  // Which device would the engine pick? Create a context the way the engine does (environment
  // options), without the process-wide one's "using CPU paths" line.
  Result<gpu::Context> context = gpu::Context::create(gpu::ContextOptions::fromEnvironment());
  if (context.ok()) {
    out["selected"] = context->device().name;
  } else {
    out["selected"] = nullptr;
    out["reason"] = context.error().message;
  }

  if (json) {
    std::cout << out.dump() << "\n";
    return kExitOk;
  }
  if (!devices.ok()) {
    std::printf("no Vulkan instance: %s\n", devices.error().message.c_str());
  } else if (devices->empty()) {
    std::printf("no Vulkan devices\n");
  }
  if (devices.ok()) {
    for (const gpu::DeviceInfo& d : devices.value()) {
      std::printf("%s  [%s, Vulkan %s, %s %s]%s%s\n", d.name.c_str(),
                  std::string(gpu::deviceTypeName(d.type)).c_str(),
                  gpu::apiVersionString(d.api_version).c_str(), d.driver_name.c_str(),
                  d.driver_info.c_str(), d.usable ? "" : "  unusable: ", d.unusable_reason.c_str());
    }
  }
  if (context.ok()) {
    std::printf("selected: %s\n", context->device().name.c_str());
  } else {
    std::printf("selected: none (%s); the engine runs its CPU paths\n",
                context.error().message.c_str());
  }
  return kExitOk;
}

}  // namespace

void addDevicesCommand(CLI::App& app, Action& run) {
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("devices", "List Vulkan devices and the one the engine uses");
  cmd->add_flag("--json", *json, "End with one JSON object");
  cmd->callback([json, &run] { run = [json] { return runDevices(*json); }; });
}

}  // namespace coab::host
