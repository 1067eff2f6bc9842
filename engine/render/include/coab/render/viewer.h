// The interactive viewer of implicit scenes (`coabstract view`, DESIGN.md section 8): a GLFW
// window (Debian libglfw3) on a Vulkan swapchain (coab/gpu/presenter.h). Every frame is ray
// marched (the GPU kernel of gpu_raymarch.h or its CPU twin), shaded or inked (shading.h) on the
// CPU side, and copied into the window; no tessellation and no graphics pipeline. It runs on any
// X11 display, a virtual one (Xvfb) with lavapipe included.
//
// Controls (viewer_controls.h gives their exact effect):
//   left drag            orbit (0.25 degrees per pixel); arrow keys orbit by 15 / 10 degrees
//   right or middle drag, shift + left drag   pan (the scene follows the pointer)
//   wheel, Z / X         zoom in / out (10% per notch or key)
//   click                select the instance under the pointer (background: none)
//   Tab, shift + Tab     select the next / previous instance
//   ] + PageUp / [ - PageDown   level up (finer) / down (coarser): the selected instance, or
//                        every instance when none is selected
//   S                    toggle the style (shaded / pen and ink)
//   V, 1..9, A           next named view, the n-th named view, the automatic framing
//   H, Home, 0           back to the initial view
//   P, F12               screenshot: the swapchain image read back, as PNG
//   Escape               clear the selection, else quit; Q quits
// While a mouse button is held, frames are rendered at interactive_scale of the window's
// resolution and enlarged (nearest pixel); the full resolution follows on release. The
// selected instance is tinted blue.
//
// A script (options.script: actions, e.g. parseViewerScript's of viewer_controls.h's syntax)
// runs one command per frame after the first frame is shown, so a session can be driven without
// input (tests, recordings); a screenshot command captures the window after every earlier command
// has taken effect.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"
#include "coab/render/viewer_controls.h"

namespace coab::render {

enum class ViewerBackend {
  // gpu on a real GPU; march-cpu on a CPU Vulkan device (lavapipe), where the CPU twin is about
  // twice as fast on real scenes (docs/BENCHMARKS.md, the viewer: the street at 960 x 540).
  kAuto,
  kGpu,       // the compute ray marcher on the window's device
  kMarchCpu,  // its CPU twin (render_scene.h: marchCpu)
};

struct ViewerOptions {
  int width = 960;  // window size in screen coordinates, [16, 8192]
  int height = 540;
  Style style = Style::kShaded;
  LevelChoice levels;  // the initial level of each instance
  std::string view;    // initial view: "" (the scene's first, else automatic), "auto", a name
  ViewerBackend backend = ViewerBackend::kAuto;
  std::vector<ViewerAction> script;            // run after the first frame; empty = none
  std::filesystem::path screenshot_dir = ".";  // for numbered screenshots
  std::string title = "coabstract view";       // the window title's first part
  double interactive_scale = 0.5;              // (0, 1]: resolution while dragging
  MarchOptions march;       // marching and shading (width, height: the window's; threads: CPU twin)
  bool validation = false;  // Vulkan validation (a message is reported as an event)
  std::string device_filter;  // Vulkan device name filter (context.h), "" = by type
  int max_frames = 0;         // quit after this many frames are shown; 0 = no limit
};

struct ViewerEvent {
  enum class Kind {
    kReady,       // the first frame is shown; text = device and backend
    kFrame,       // a frame was shown: width x height, ms to render and show it
    kMessage,     // a change for the terminal ("style pen", "instance 2: level 3 of 7")
    kScreenshot,  // text = the PNG's path
    kWarning,     // a validation message, a failed screenshot
  };
  Kind kind = Kind::kMessage;
  std::string text;
  int width = 0;
  int height = 0;
  double ms = 0.0;
};

// Opens the window on `scene` and runs until the user quits, the window is closed, the script
// quits or max_frames frames were shown. Events go to `on_event` (may be empty), on the calling
// thread. Errors: kInvalidArgument (options out of range, an invalid scene, an unknown view),
// kUnsupported (no window system: GLFW cannot open a display, e.g. DISPLAY unset; Vulkan cannot
// present to it), kGpuUnavailable (no Vulkan device), kGpuError, and render errors.
Status runViewer(const implicit::Scene& scene, const ViewerOptions& options,
                 const std::function<void(const ViewerEvent&)>& on_event);

}  // namespace coab::render
