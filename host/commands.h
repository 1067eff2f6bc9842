// Subcommands of the coabstract program. Each add*Command registers its options on `app` and
// stores the action to run in `run`; main() runs it after parsing and returns its exit code:
// 0 success, 1 bad input (a file that cannot be used), 2 usage error (bad options).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace coab::host {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;
inline constexpr int kExitUsage = 2;

using Action = std::function<int()>;

void addInfoCommand(CLI::App& app, Action& run);
void addDevicesCommand(CLI::App& app, Action& run);

}  // namespace coab::host
