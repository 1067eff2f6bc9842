// The interactive viewer (viewer.h): a GLFW window, input turned into viewer actions
// (viewer_controls.h), frames ray marched and composed on demand, shown through the presenter.
//
// References: the GLFW 3.3 documentation ("Vulkan guide": glfwGetRequiredInstanceExtensions,
// glfwCreateWindowSurface; "Input guide": callbacks and event processing).
#include "coab/render/viewer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <new>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <vulkan/vulkan.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "coab/gpu/context.h"
#include "coab/gpu/presenter.h"
#include "coab/render/contact_sheet.h"
#include "coab/render/gpu_raymarch.h"
#include "coab/render/viewer_controls.h"

namespace coab::render {

namespace {

constexpr double kOrbitDegreesPerPixel = 0.25;
constexpr double kZoomStep = 0.9;
constexpr double kClickPixels = 3.0;  // a press and release closer than this is a click
const glm::vec3 kHighlight{0.24f, 0.47f, 1.0f};
constexpr float kHighlightMix = 0.4f;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "viewer: " + message);
}

// The last GLFW error (glfwSetErrorCallback takes a plain function).
std::string& glfwErrorText() {
  static std::string text;
  return text;
}
void onGlfwError(int /*code*/, const char* description) {
  try {
    glfwErrorText() = description != nullptr ? description : "unknown GLFW error";
  } catch (...) {
  }
}

// glfwInit / glfwTerminate and one window, released in that order.
struct GlfwSession {
  bool initialized = false;
  GLFWwindow* window = nullptr;
  ~GlfwSession() {
    if (window != nullptr) glfwDestroyWindow(window);
    if (initialized) glfwTerminate();
  }
};

// What the callbacks collect between two frames.
struct Input {
  std::deque<ViewerAction> actions;
  std::vector<std::uint32_t> pick;  // the last full frame's instance ids, for clicks
  int pick_width = 0;
  int pick_height = 0;
  bool pressed = false;  // a mouse button is down
  int button = 0;
  bool shift = false;
  double press_x = 0.0, press_y = 0.0, last_x = 0.0, last_y = 0.0;
  bool moved = false;  // beyond kClickPixels since the press
  bool resized = true;
  bool released = false;  // a drag ended: show the full resolution
};

Input& inputOf(GLFWwindow* window) {
  return *static_cast<Input*>(glfwGetWindowUserPointer(window));
}

void push(Input& in, ViewerActionKind kind, double a = 0.0, double b = 0.0, std::int64_t n = 0) {
  ViewerAction action;
  action.kind = kind;
  action.a = a;
  action.b = b;
  action.n = n;
  in.actions.push_back(std::move(action));
}

void onKey(GLFWwindow* window, int key, int /*scancode*/, int act, int mods) {
  if (act != GLFW_PRESS && act != GLFW_REPEAT) return;
  try {
    Input& in = inputOf(window);
    using K = ViewerActionKind;
    switch (key) {
      case GLFW_KEY_LEFT:
        push(in, K::kOrbit, -15.0, 0.0);
        break;
      case GLFW_KEY_RIGHT:
        push(in, K::kOrbit, 15.0, 0.0);
        break;
      case GLFW_KEY_UP:
        push(in, K::kOrbit, 0.0, 10.0);
        break;
      case GLFW_KEY_DOWN:
        push(in, K::kOrbit, 0.0, -10.0);
        break;
      case GLFW_KEY_Z:
        push(in, K::kZoom, kZoomStep);
        break;
      case GLFW_KEY_X:
        push(in, K::kZoom, 1.0 / kZoomStep);
        break;
      case GLFW_KEY_RIGHT_BRACKET:
      case GLFW_KEY_EQUAL:
      case GLFW_KEY_KP_ADD:
      case GLFW_KEY_PAGE_UP:
        push(in, K::kLevelDelta, 0.0, 0.0, 1);
        break;
      case GLFW_KEY_LEFT_BRACKET:
      case GLFW_KEY_MINUS:
      case GLFW_KEY_KP_SUBTRACT:
      case GLFW_KEY_PAGE_DOWN:
        push(in, K::kLevelDelta, 0.0, 0.0, -1);
        break;
      case GLFW_KEY_TAB:
        push(in, K::kSelect, 0.0, 0.0, (mods & GLFW_MOD_SHIFT) != 0 ? kSelectPrev : kSelectNext);
        break;
      case GLFW_KEY_S:
        push(in, K::kStyleToggle);
        break;
      case GLFW_KEY_V:
        push(in, K::kViewNext);
        break;
      case GLFW_KEY_A: {
        ViewerAction a;
        a.kind = K::kView;
        a.text = "auto";
        in.actions.push_back(std::move(a));
        break;
      }
      case GLFW_KEY_H:
      case GLFW_KEY_HOME:
      case GLFW_KEY_0:
        push(in, K::kHome);
        break;
      case GLFW_KEY_P:
      case GLFW_KEY_F12:
        if (act == GLFW_PRESS) push(in, K::kScreenshot);
        break;
      case GLFW_KEY_Q:
        push(in, K::kQuit);
        break;
      case GLFW_KEY_ESCAPE:
        push(in, K::kEscape);
        break;
      default:
        if (key >= GLFW_KEY_1 && key <= GLFW_KEY_9) {
          // The n-th named view: resolved against the scene's list in the loop.
          ViewerAction a;
          a.kind = K::kView;
          a.n = key - GLFW_KEY_1;
          a.text = "#";
          in.actions.push_back(std::move(a));
        }
        break;
    }
  } catch (...) {
    // Out of memory in a callback: the key is lost.
  }
}

void onMouseButton(GLFWwindow* window, int button, int act, int mods) {
  try {
    Input& in = inputOf(window);
    double x = 0.0, y = 0.0;
    glfwGetCursorPos(window, &x, &y);
    if (act == GLFW_PRESS && !in.pressed) {
      in.pressed = true;
      in.button = button;
      in.shift = (mods & GLFW_MOD_SHIFT) != 0;
      in.press_x = in.last_x = x;
      in.press_y = in.last_y = y;
      in.moved = false;
    } else if (act == GLFW_RELEASE && in.pressed && button == in.button) {
      in.pressed = false;
      in.released = true;
      if (!in.moved && button == GLFW_MOUSE_BUTTON_LEFT) {
        // A click: the instance under the pointer in the last full frame (window coordinates
        // scaled to its pixels).
        int ww = 1, wh = 1;
        glfwGetWindowSize(window, &ww, &wh);
        std::int64_t picked = kSelectNone;
        if (in.pick_width > 0 && ww > 0 && wh > 0) {
          const int px = std::clamp(static_cast<int>(x * in.pick_width / ww), 0, in.pick_width - 1);
          const int py =
              std::clamp(static_cast<int>(y * in.pick_height / wh), 0, in.pick_height - 1);
          const std::uint32_t id = in.pick[static_cast<std::size_t>(py) * in.pick_width + px];
          if (id != kNoInstance) picked = id;
        }
        push(in, ViewerActionKind::kSelect, 0.0, 0.0, picked);
      }
    }
  } catch (...) {
  }
}

void onCursor(GLFWwindow* window, double x, double y) {
  try {
    Input& in = inputOf(window);
    if (!in.pressed) return;
    if (std::hypot(x - in.press_x, y - in.press_y) > kClickPixels) in.moved = true;
    if (!in.moved) return;
    const double dx = x - in.last_x, dy = y - in.last_y;
    in.last_x = x;
    in.last_y = y;
    const bool pan = in.button != GLFW_MOUSE_BUTTON_LEFT || in.shift;
    if (pan) {
      int ww = 1, wh = 1;
      glfwGetWindowSize(window, &ww, &wh);
      const double h = std::max(1, wh);
      push(in, ViewerActionKind::kPan, dx / h, dy / h);
    } else {
      push(in, ViewerActionKind::kOrbit, dx * kOrbitDegreesPerPixel, dy * kOrbitDegreesPerPixel);
    }
  } catch (...) {
  }
}

void onScroll(GLFWwindow* window, double /*x*/, double y) {
  try {
    if (y != 0.0 && std::isfinite(y)) {
      push(inputOf(window), ViewerActionKind::kZoom,
           std::pow(kZoomStep, std::clamp(y, -10.0, 10.0)));
    }
  } catch (...) {
  }
}

void onFramebufferSize(GLFWwindow* window, int, int) {
  inputOf(window).resized = true;
}

// The scene with each instance at the state's level.
implicit::Scene withLevels(const implicit::Scene& scene, const ViewerState& state) {
  implicit::Scene out;
  out.spectra = scene.spectra;
  out.views = scene.views;
  out.instances = scene.instances;
  for (std::size_t i = 0; i < out.instances.size(); ++i)
    out.instances[i].level = state.levels[i];
  return out;
}

// `image` enlarged to width x height by nearest pixel.
Image enlarge(const Image& image, int width, int height) {
  if (image.width == width && image.height == height) return image;
  Image out;
  out.width = width;
  out.height = height;
  out.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const int sy = std::min(image.height - 1, y * image.height / height);
    for (int x = 0; x < width; ++x) {
      const int sx = std::min(image.width - 1, x * image.width / width);
      const std::size_t s = (static_cast<std::size_t>(sy) * image.width + sx) * 3;
      const std::size_t d = (static_cast<std::size_t>(y) * width + x) * 3;
      std::copy_n(image.rgb.begin() + static_cast<std::ptrdiff_t>(s), 3,
                  out.rgb.begin() + static_cast<std::ptrdiff_t>(d));
    }
  }
  return out;
}

// The first "coabstract-view-NNNN.png" in `dir` that does not exist yet.
std::filesystem::path nextScreenshotPath(const std::filesystem::path& dir) {
  for (int n = 1; n < 100000; ++n) {
    char name[32];
    std::snprintf(name, sizeof(name), "coabstract-view-%04d.png", n);
    std::error_code ec;
    if (!std::filesystem::exists(dir / name, ec)) return dir / name;
  }
  return dir / "coabstract-view.png";
}

std::string windowTitle(const ViewerOptions& o, const ViewerState& s,
                        const std::vector<implicit::SceneView>& views) {
  std::string title = o.title + " - ";
  title += s.style == Style::kShaded ? "shaded" : "pen";
  if (s.view_index >= 0) title += " - view " + views[static_cast<std::size_t>(s.view_index)].name;
  if (s.selected >= 0) {
    const auto i = static_cast<std::size_t>(s.selected);
    title += " - instance " + std::to_string(i) + " level " + std::to_string(s.levels[i]) + "/" +
             std::to_string(s.level_counts[i]);
  }
  return title;
}

}  // namespace

Status runViewer(const implicit::Scene& scene, const ViewerOptions& o,
                 const std::function<void(const ViewerEvent&)>& on_event) {
  auto emit = [&](ViewerEvent::Kind kind, std::string text, int w = 0, int h = 0, double ms = 0) {
    if (on_event) on_event(ViewerEvent{kind, std::move(text), w, h, ms});
  };
  if (o.width < 16 || o.width > 8192 || o.height < 16 || o.height > 8192) {
    return invalid("window size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                   " (each side must be 16..8192)");
  }
  if (!(o.interactive_scale > 0.0 && o.interactive_scale <= 1.0)) {
    return invalid("interactive scale must be in (0, 1]");
  }
  if (o.max_frames < 0) return invalid("max_frames must be >= 0");
  const std::vector<ViewerAction>& script = o.script;
  try {
    // The render scene at the initial levels (also validates the scene), then the state.
    Result<RenderScene> rs = buildRenderScene(scene, o.levels);
    if (!rs.ok()) return rs.error();
    Result<ViewerState> initial = initialViewerState(
        scene, rs->bounds, static_cast<double>(o.width) / o.height, o.levels, o.view, o.style);
    if (!initial.ok()) return initial.error();
    ViewerState state = std::move(initial).value();
    {
      // The render scene must show the state's levels (the same as o.levels resolved).
      Result<RenderScene> at = buildRenderScene(withLevels(scene, state), LevelChoice{});
      if (!at.ok()) return at.error();
      rs = std::move(at);
    }

    GlfwSession glfw;
    glfwSetErrorCallback(onGlfwError);
    if (glfwInit() != GLFW_TRUE) {
      return makeError(ErrorCode::kUnsupported,
                       "viewer: no window system (" + glfwErrorText() +
                           "); set DISPLAY, or run under a virtual display: xvfb-run -a "
                           "coabstract view ...");
    }
    glfw.initialized = true;
    if (glfwVulkanSupported() != GLFW_TRUE) {
      return makeError(ErrorCode::kGpuUnavailable,
                       "viewer: GLFW finds no Vulkan loader or no window-system support in it");
    }
    std::uint32_t extension_count = 0;
    const char** extensions = glfwGetRequiredInstanceExtensions(&extension_count);
    if (extensions == nullptr) {
      return makeError(
          ErrorCode::kUnsupported,
          "viewer: Vulkan cannot present to this window system (" + glfwErrorText() + ")");
    }
    gpu::ContextOptions co;
    co.validation = o.validation;
    co.device_filter = o.device_filter;
    co.presentation = true;
    for (std::uint32_t i = 0; i < extension_count; ++i)
      co.instance_extensions.push_back(extensions[i]);
    Result<gpu::Context> context = gpu::Context::create(co);
    if (!context.ok()) return context.error().withContext("viewer");

    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfw.window = glfwCreateWindow(o.width, o.height, o.title.c_str(), nullptr, nullptr);
    if (glfw.window == nullptr) {
      return makeError(ErrorCode::kUnsupported,
                       "viewer: cannot open a window (" + glfwErrorText() + ")");
    }
    Input input;
    glfwSetWindowUserPointer(glfw.window, &input);
    glfwSetKeyCallback(glfw.window, onKey);
    glfwSetMouseButtonCallback(glfw.window, onMouseButton);
    glfwSetCursorPosCallback(glfw.window, onCursor);
    glfwSetScrollCallback(glfw.window, onScroll);
    glfwSetFramebufferSizeCallback(glfw.window, onFramebufferSize);

    VkSurfaceKHR surface = VK_NULL_HANDLE;
    const VkResult made = glfwCreateWindowSurface(
        static_cast<VkInstance>(context->instanceHandle()), glfw.window, nullptr, &surface);
    if (made != VK_SUCCESS) {
      return makeError(
          ErrorCode::kUnsupported,
          "viewer: cannot make a Vulkan surface for the window (" + glfwErrorText() + ")");
    }
    Result<gpu::Presenter> presenter =
        gpu::Presenter::create(*context, reinterpret_cast<std::uint64_t>(surface));
    if (!presenter.ok()) return presenter.error().withContext("viewer");

    bool use_gpu = o.backend == ViewerBackend::kGpu;
    if (o.backend == ViewerBackend::kAuto)
      use_gpu = context->device().type != gpu::DeviceType::kCpu;
    std::optional<GpuRayMarcher> marcher;
    if (use_gpu) {
      Result<GpuRayMarcher> m = GpuRayMarcher::create(*context);
      if (!m.ok()) return m.error().withContext("viewer");
      marcher.emplace(std::move(m).value());
    }
    const std::string device = context->device().name + (use_gpu ? ", gpu" : ", march-cpu");

    std::size_t validation_seen = 0;
    auto reportValidation = [&] {
      const std::size_t count = context->validationMessageCount();
      if (count > validation_seen) {
        emit(ViewerEvent::Kind::kWarning,
             "Vulkan validation: " + context->validationLog()->describeFrom(validation_seen));
        validation_seen = count;
      }
    };

    Image shown;  // the last image shown, at the framebuffer's size
    bool dirty = true, preview = false, ready = false;
    int frames = 0;
    std::size_t script_next = 0;
    std::optional<std::filesystem::path> screenshot;
    while (true) {
      int fw = 0, fh = 0;
      glfwGetFramebufferSize(glfw.window, &fw, &fh);
      const bool visible = fw > 0 && fh > 0;
      if (input.released) {
        input.released = false;
        if (preview) dirty = true;
      }
      if (visible && (dirty || input.resized)) {
        // A frame: preview resolution while a button is held, else full.
        const auto t0 = std::chrono::steady_clock::now();
        preview = input.pressed && input.moved && o.interactive_scale < 1.0;
        const double scale = preview ? o.interactive_scale : 1.0;
        MarchOptions mo = o.march;
        mo.width = std::max(1, static_cast<int>(std::lround(fw * scale)));
        mo.height = std::max(1, static_cast<int>(std::lround(fh * scale)));
        Result<RenderBuffers> buffers =
            marcher ? marcher->render(*rs, state.camera, mo) : marchCpu(*rs, state.camera, mo);
        if (!buffers.ok()) return buffers.error().withContext("viewer");
        Result<Image> image = composeImage(*buffers, state.style, mo.shading, &state.camera);
        if (!image.ok()) return image.error().withContext("viewer");
        if (state.selected >= 0) {
          for (std::size_t p = 0; p < buffers->instance.size(); ++p) {
            if (buffers->instance[p] != static_cast<std::uint32_t>(state.selected)) continue;
            for (int c = 0; c < 3; ++c) {
              float v = image->rgb[3 * p + c] * (1.0f - kHighlightMix) +
                        255.0f * kHighlight[c] * kHighlightMix;
              image->rgb[3 * p + c] =
                  static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 255.0f)));
            }
          }
        }
        if (!preview) {
          input.pick = std::move(buffers->instance);
          input.pick_width = mo.width;
          input.pick_height = mo.height;
        }
        shown = enlarge(*image, fw, fh);
        std::vector<std::uint8_t> back;
        COAB_TRY(presenter->present(shown.rgb, fw, fh, screenshot ? &back : nullptr));
        if (screenshot) shown.rgb = std::move(back);
        dirty = false;
        input.resized = false;
        ++frames;
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        glfwSetWindowTitle(glfw.window, windowTitle(o, state, scene.views).c_str());
        if (!ready) {
          ready = true;
          emit(ViewerEvent::Kind::kReady, device, fw, fh, ms);
        }
        emit(ViewerEvent::Kind::kFrame, preview ? "preview" : "full", fw, fh, ms);
      } else if (screenshot && visible && shown.width == fw && shown.height == fh) {
        std::vector<std::uint8_t> back;
        COAB_TRY(presenter->present(shown.rgb, fw, fh, &back));
        shown.rgb = std::move(back);
      }
      if (screenshot) {
        // shown.rgb holds the swapchain image read back.
        const Status written = writePng(*screenshot, shown);
        if (written.ok()) {
          emit(ViewerEvent::Kind::kScreenshot, screenshot->string(), shown.width, shown.height);
        } else {
          emit(ViewerEvent::Kind::kWarning, "screenshot: " + written.error().message);
        }
        screenshot.reset();
      }
      reportValidation();
      if (state.quit || glfwWindowShouldClose(glfw.window)) break;
      if (o.max_frames > 0 && frames >= o.max_frames) break;

      // Input: one script command per frame once the first frame is shown, and the window's
      // events.
      if (ready && script_next < script.size()) {
        input.actions.push_back(script[script_next++]);
        glfwPollEvents();
      } else if (visible && (dirty || input.pressed)) {
        glfwPollEvents();
      } else {
        glfwWaitEventsTimeout(0.25);
      }
      while (!input.actions.empty()) {
        ViewerAction action = std::move(input.actions.front());
        input.actions.pop_front();
        if (action.kind == ViewerActionKind::kView && action.text == "#") {
          if (action.n >= static_cast<std::int64_t>(scene.views.size())) continue;
          action.text = scene.views[static_cast<std::size_t>(action.n)].name;
        }
        if (action.kind == ViewerActionKind::kScreenshot) {
          screenshot = action.text.empty() ? nextScreenshotPath(o.screenshot_dir)
                                           : std::filesystem::path(action.text);
          // The screenshot shows every earlier action: handle the rest next frame.
          if (!input.actions.empty() || dirty) break;
          continue;
        }
        Result<ViewerChange> change = applyViewerAction(state, action, scene.views);
        if (!change.ok()) {
          emit(ViewerEvent::Kind::kWarning, change.error().message);
          continue;
        }
        if (!change->message.empty()) emit(ViewerEvent::Kind::kMessage, change->message);
        if (change->levels) {
          Result<RenderScene> at = buildRenderScene(withLevels(scene, state), LevelChoice{});
          if (!at.ok()) return at.error().withContext("viewer");
          rs = std::move(at);
        }
        if (change->camera || change->levels || change->style || change->selection) dirty = true;
        if (state.quit) break;
      }
    }
    COAB_TRY(context->waitIdle());
    reportValidation();
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "viewer: out of host memory");
  }
}

}  // namespace coab::render
