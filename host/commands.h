// Subcommands of the coabstract program. Each add*Command registers its options on `app` and
// stores the action to run in `run`; main() runs it after parsing and returns its exit code:
// 0 success, 1 bad input (a file that cannot be used), 2 usage error (bad options).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "coab/core/result.h"

namespace coab::host {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;
inline constexpr int kExitUsage = 2;

using Action = std::function<int()>;

// Level words of export and render: "first" -> kLevelFirst, "last" -> kLevelLast, "chosen" ->
// kLevelChosen, a number K >= 1 -> K; nullopt for anything else.
inline constexpr int kLevelFirst = 0;
inline constexpr int kLevelLast = -1;
inline constexpr int kLevelChosen = -2;
std::optional<int> parseLevelWord(const std::string& word);

// The mesh files directly in `folder` (by extension, mesh::formatFromName), sorted by name.
// Errors: kIoError "<folder>: cannot list folder: ...", kEmpty "<folder>: folder holds no mesh
// files" (host_paths.cpp).
Result<std::vector<std::filesystem::path>> meshFilesInFolder(const std::filesystem::path& folder);

// The user's cache folder for the program: $XDG_CACHE_HOME/coabstract, else
// ~/.cache/coabstract; empty when neither variable is set.
std::filesystem::path userCacheDir();

void addInfoCommand(CLI::App& app, Action& run);
void addDevicesCommand(CLI::App& app, Action& run);
void addConvertCommand(CLI::App& app, Action& run);
void addExportCommand(CLI::App& app, Action& run);
// `bench <kernel>` (cmd_bench.cpp): performance measurements (diffusion, scoring, coabstraction,
// render).
void addBenchCommand(CLI::App& app, Action& run);
// `spectrum MESH -o OUT.coab` (cmd_spectrum.cpp): the abstraction spectrum of one mesh.
void addSpectrumCommand(CLI::App& app, Action& run);
// `collection INPUTS... -o OUT.coabscene` (cmd_collection.cpp): the co-abstraction of a collection.
void addCollectionCommand(CLI::App& app, Action& run);
// `render SCENE -o OUT.png` (cmd_render.cpp): a scene or spectrum ray marched (GPU or CPU) or
// ray cast by the Embree reference, shaded or in pen and ink, to a PNG image.
void addRenderCommand(CLI::App& app, Action& run);
// `view SCENE` (cmd_view.cpp): an interactive window (GLFW, Vulkan swapchain) on a scene.
void addViewCommand(CLI::App& app, Action& run);

// `info` for spectrum and scene files (.coab, .coabscene, .json): prints the report of one file
// (one JSON line with `json`); returns the exit code (0, or 1 when the file is bad).
int runCoabInfo(const std::string& path, bool json);

}  // namespace coab::host
