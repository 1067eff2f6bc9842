// `coabstract view SCENE [--width W] [--height H] [--style shaded|pen]
//      [--level K|chosen|first|last] [--view NAME|auto] [--backend auto|gpu|march-cpu]
//      [--script TEXT] [--script-file FILE] [--screenshot-dir DIR] [--max-frames N] [--quiet]`
// opens an interactive window on a scene (.coabscene or its JSON form) or one spectrum (.coab or
// its JSON form), ray marched without tessellation (render/viewer.h lists the controls). It needs
// an X11 display; on a machine without one, run it under a virtual display:
//   xvfb-run -a coabstract view scene.coabscene --script "orbit 30 0; screenshot a.png; quit"
// Levels and views as for render (a spectrum starts at its last level; a scene at its chosen
// levels and its first named view). Backends: gpu (the compute ray marcher on the window's
// Vulkan device), march-cpu (its CPU twin), auto (gpu on a real GPU, march-cpu on lavapipe,
// where the CPU twin is about twice as fast on real scenes). COAB_VULKAN_DEVICE and
// COAB_VULKAN_VALIDATION apply.
//
// Output: the controls (unless --quiet), then one line per event: "view: ready: DEVICE, W x H,
// T ms", "view: screenshot PATH", changes such as "view: style pen"; warnings on stderr.
// Exit codes: 0 the window was closed or quit; 1 the input cannot be read, no display or Vulkan
// device, or a failure while running; 2 usage (options out of range, a script that does not
// parse, an unknown view or level).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "coab/core/file_io.h"
#include "coab/gpu/context.h"
#include "coab/render/viewer.h"
#include "coab/render/viewer_controls.h"
#include "commands.h"
#include "scene_input.h"

namespace coab::host {

namespace {

struct ViewCliOptions {
  std::string input;
  int width = 960;
  int height = 540;
  std::string style = "shaded";
  std::string level;
  std::string view;
  std::string backend = "auto";
  std::string script;
  std::string script_file;
  std::string screenshot_dir = ".";
  int max_frames = 0;
  bool quiet = false;
};

constexpr const char* kControls =
    "view: controls: left drag orbit, right/middle or shift+left drag pan, wheel or Z/X zoom,\n"
    "  click or Tab select, ]/[ or PageUp/PageDown level up/down (selected or all), S style,\n"
    "  V/1..9/A views, H home, P or F12 screenshot, Escape deselect or quit, Q quit\n";

int usage(const std::string& message) {
  std::fprintf(stderr, "coabstract: view: %s\n", message.c_str());
  return kExitUsage;
}

int runView(const ViewCliOptions& o) {
  render::ViewerOptions vo;
  vo.width = o.width;
  vo.height = o.height;
  if (o.style == "shaded") {
    vo.style = render::Style::kShaded;
  } else if (o.style == "pen") {
    vo.style = render::Style::kPen;
  } else {
    return usage("--style \"" + o.style + "\" (use shaded or pen)");
  }
  if (o.backend == "auto") {
    vo.backend = render::ViewerBackend::kAuto;
  } else if (o.backend == "gpu") {
    vo.backend = render::ViewerBackend::kGpu;
  } else if (o.backend == "march-cpu") {
    vo.backend = render::ViewerBackend::kMarchCpu;
  } else {
    return usage("--backend \"" + o.backend + "\" (use auto, gpu or march-cpu)");
  }
  if (o.width < 16 || o.width > 8192 || o.height < 16 || o.height > 8192) {
    return usage("window size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                 " (each side must be 16..8192)");
  }
  if (o.max_frames < 0) return usage("--max-frames must be >= 0");
  if (!o.script.empty() && !o.script_file.empty()) {
    return usage("give --script or --script-file, not both");
  }
  std::string script_text = o.script;
  if (!o.script_file.empty()) {
    Result<std::string> text = readFile(o.script_file, 1 << 20);
    if (!text.ok()) {
      std::fprintf(stderr, "coabstract: %s\n", text.error().message.c_str());
      return kExitBadInput;
    }
    script_text = std::move(text).value();
  }
  Result<std::vector<render::ViewerAction>> script = render::parseViewerScript(script_text);
  if (!script.ok()) return usage(script.error().message);
  vo.script = std::move(script).value();
  vo.screenshot_dir = o.screenshot_dir;
  vo.view = o.view;
  vo.max_frames = o.max_frames;
  const gpu::ContextOptions env = gpu::ContextOptions::fromEnvironment();
  vo.validation = env.validation;
  vo.device_filter = env.device_filter;

  Result<SceneInput> in = readSceneInput(o.input);
  if (!in.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", in.error().message.c_str());
    return kExitBadInput;
  }
  Result<render::LevelChoice> levels =
      levelChoiceOf(*in, o.level.empty() ? defaultLevelWord(*in) : o.level);
  if (!levels.ok()) return usage(levels.error().message);
  vo.levels = *levels;
  if (Result<const implicit::SceneView*> v = viewOf(*in, o.view); !v.ok()) {
    return usage(v.error().message);
  }
  vo.title = "coabstract view " + o.input;

  if (!o.quiet) std::fputs(kControls, stdout);
  std::fflush(stdout);
  const bool quiet = o.quiet;
  const Status run = render::runViewer(in->scene, vo, [quiet](const render::ViewerEvent& e) {
    using K = render::ViewerEvent::Kind;
    switch (e.kind) {
      case K::kReady:
        std::printf("view: ready: %s, %d x %d, %.1f ms\n", e.text.c_str(), e.width, e.height, e.ms);
        break;
      case K::kFrame:
        return;  // one line per frame would flood the terminal
      case K::kMessage:
        if (!quiet) std::printf("view: %s\n", e.text.c_str());
        break;
      case K::kScreenshot:
        std::printf("view: screenshot %s (%d x %d)\n", e.text.c_str(), e.width, e.height);
        break;
      case K::kWarning:
        std::fprintf(stderr, "coabstract: view: %s\n", e.text.c_str());
        break;
    }
    std::fflush(stdout);
  });
  if (!run.ok()) {
    std::fprintf(stderr, "coabstract: view: %s\n", run.error().message.c_str());
    return run.error().code == ErrorCode::kParseError ||
                   run.error().code == ErrorCode::kInvalidArgument
               ? kExitUsage
               : kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

void addViewCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<ViewCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Interactive window on a scene or a spectrum (X11; xvfb-run for a virtual display)");
  cmd->add_option("input", o->input, "Scene or spectrum file (.coabscene, .coab or .json)")
      ->required();
  cmd->add_option("--width", o->width, "Window width (default 960)");
  cmd->add_option("--height", o->height, "Window height (default 540)");
  cmd->add_option("--style", o->style, "shaded (default) or pen");
  cmd->add_option("--level", o->level,
                  "Initial level: chosen (scene default), first, last (spectrum default) or K");
  cmd->add_option("--view", o->view, "Initial named view, or auto (default: the scene's first)");
  cmd->add_option("--backend", o->backend,
                  "auto (default: gpu on a real GPU, march-cpu on lavapipe), gpu or march-cpu");
  cmd->add_option("--script", o->script,
                  "Commands run one per frame, e.g. \"orbit 30 0; level +1; screenshot a.png; "
                  "quit\"");
  cmd->add_option("--script-file", o->script_file, "Read the script from a file");
  cmd->add_option("--screenshot-dir", o->screenshot_dir,
                  "Folder of numbered screenshots (P or F12; default the current folder)");
  cmd->add_option("--max-frames", o->max_frames, "Quit after N frames (0 = no limit)");
  cmd->add_flag("--quiet", o->quiet, "Print only the ready line, screenshots and warnings");
  cmd->callback([o, &run] { run = [o] { return runView(*o); }; });
}

}  // namespace coab::host
