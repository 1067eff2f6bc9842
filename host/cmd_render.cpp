// `coabstract render SCENE -o OUT.png [--width W] [--height H] [--style shaded|pen]
//      [--backend auto|gpu|cpu|march-cpu] [--level K|chosen|first|last] [--resolution N]
//      [--view NAME|auto] [--threads T] [--json]`
// renders a scene (.coabscene or its .json form: every instance at its level) or one spectrum
// (.coab or its .json form: one instance at the identity) to a PNG image (DESIGN.md section 8).
//
// Levels count from 1 (the most abstract): chosen (scenes only, their default) is the level the
// co-abstraction chose for each instance; first, last (the spectrum default) or K that level of
// every model, K clamped to each model's last level in a scene (a spectrum must have level K).
// The camera: --view NAME is the scene's named view NAME (implicit::SceneView: its eye, target,
// up and field of view); --view auto frames the scene's bounds (render::frameBounds: from the
// front-right and above, 40 degrees vertical field of view). The default is the scene's first
// view when it has views, else auto; a spectrum has no views, only auto. Backends:
//   gpu        the Vulkan compute ray marcher (render/gpu_raymarch.h) on
//   coab::gpu::defaultContext()
//              (COAB_VULKAN_DEVICE picks the device);
//   march-cpu  its CPU twin (render::marchCpu);
//   cpu        the Embree reference: a tessellation of every geometry at --resolution cells
//              (default 256) along its longest side, ray cast (render/reference_renderer.h);
//   auto       (the default) gpu when a Vulkan device can run it, else march-cpu.
// Styles (render/shading.h): shaded (diffuse, sky/ground ambient, shadows, ambient occlusion)
// or pen (outlines at silhouettes and creases, hatching by tone, as in the paper's figure 3).
//
// Output: one line "render: OUT.png: W x H, STYLE, BACKEND (DEVICE), N instances, T ms"; with
// --json instead one JSON object (the last line) with width, height, backend, device, ms (the
// whole render: scene preparation, tessellation where there is one, rendering and shading; not
// reading or writing files), prepare_ms, render_ms, instances, style, output, level, view (the
// view's name, or "auto"), and for cpu resolution, tessellate_ms, build_ms and triangles.
// Exit codes: 0 ok; 1 the input cannot be read or rendered, or the image cannot be written;
// 2 usage (an unknown style, backend or level word, sizes out of range, a level the spectrum
// does not have, chosen for a spectrum, --view naming a view the input does not have (the
// message lists the input's views), --backend gpu without a usable device).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "coab/core/file_io.h"
#include "coab/gpu/context.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/render/camera.h"
#include "coab/render/contact_sheet.h"
#include "coab/render/gpu_raymarch.h"
#include "coab/render/reference_renderer.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"
#include "coab/render/viewer_controls.h"
#include "commands.h"
#include "scene_input.h"

namespace coab::host {

namespace {

struct RenderCliOptions {
  std::string input;
  std::string output;
  int width = 1280;
  int height = 720;
  std::string style = "shaded";
  std::string backend = "auto";
  std::string level;  // default: chosen for a scene, last for a spectrum
  std::string view;   // default: the scene's first view, else auto
  int resolution = render::kDefaultReferenceResolution;
  int threads = 0;
  bool json = false;
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int usage(const std::string& message) {
  std::fprintf(stderr, "coabstract: render: %s\n", message.c_str());
  return kExitUsage;
}

int badInput(const std::string& path, const std::string& message) {
  std::fprintf(stderr, "coabstract: %s: %s\n", path.c_str(), message.c_str());
  return kExitBadInput;
}

int runRender(const RenderCliOptions& o) {
  // Options first: usage errors do not depend on the input.
  if (o.width < 1 || o.width > 8192 || o.height < 1 || o.height > 8192) {
    return usage("image size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                 " (each side must be 1..8192)");
  }
  render::Style style;
  if (o.style == "shaded") {
    style = render::Style::kShaded;
  } else if (o.style == "pen") {
    style = render::Style::kPen;
  } else {
    return usage("--style \"" + o.style + "\" (use shaded or pen)");
  }
  if (o.backend != "auto" && o.backend != "gpu" && o.backend != "cpu" && o.backend != "march-cpu") {
    return usage("--backend \"" + o.backend + "\" (use auto, gpu, cpu or march-cpu)");
  }
  if (o.resolution < implicit::kMinResolution || o.resolution > implicit::kMaxResolution) {
    return usage("--resolution " + std::to_string(o.resolution) + " (must be " +
                 std::to_string(implicit::kMinResolution) + ".." +
                 std::to_string(implicit::kMaxResolution) + ")");
  }
  if (o.threads < 0 || o.threads > 256) return usage("--threads must be 0..256");

  Result<SceneInput> in = readSceneInput(o.input);
  if (!in.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", in.error().message.c_str());
    return kExitBadInput;
  }
  const std::string level_text = o.level.empty() ? defaultLevelWord(*in) : o.level;
  Result<render::LevelChoice> levels = levelChoiceOf(*in, level_text);
  if (!levels.ok()) return usage(levels.error().message);
  // The camera's view: a named one, or auto (framing the bounds, once they are known).
  Result<const implicit::SceneView*> named_view = viewOf(*in, o.view);
  if (!named_view.ok()) return usage(named_view.error().message);
  const implicit::Scene& scene = in->scene;
  const std::string view_name = *named_view ? (*named_view)->name : "auto";

  // The backend; auto picks the GPU when there is one.
  std::string backend = o.backend;
  const gpu::Context* context = nullptr;
  if (backend == "gpu" || backend == "auto") {
    Result<gpu::Context*> c = gpu::defaultContext();
    if (c.ok()) {
      context = *c;
      backend = "gpu";
    } else if (backend == "gpu") {
      return usage("--backend gpu: " + c.error().message);
    } else {
      backend = "march-cpu";
    }
  }
  const int threads = o.threads > 0
                          ? o.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  const auto t0 = std::chrono::steady_clock::now();
  Result<render::RenderScene> rs = render::buildRenderScene(scene, *levels);
  if (!rs.ok()) return badInput(o.input, rs.error().message);
  const render::Camera camera =
      *named_view ? render::cameraOfView(**named_view)
                  : render::frameBounds(rs->bounds, static_cast<double>(o.width) / o.height);

  nlohmann::json extra = nlohmann::json::object();
  std::string device;
  double prepare_ms = 0.0, render_ms = 0.0;
  std::optional<render::RenderBuffers> buffers;
  if (backend == "cpu") {
    render::ReferenceBuildOptions bo;
    bo.resolution = o.resolution;
    bo.threads = o.threads;
    Result<render::ReferenceScene> ref = render::ReferenceScene::build(*rs, bo);
    if (!ref.ok()) return badInput(o.input, ref.error().message);
    prepare_ms = msSince(t0);
    render::ReferenceOptions ro;
    ro.width = o.width;
    ro.height = o.height;
    ro.threads = o.threads;
    const auto t1 = std::chrono::steady_clock::now();
    Result<render::RenderBuffers> b = ref->render(camera, ro);
    if (!b.ok()) return badInput(o.input, b.error().message);
    render_ms = msSince(t1);
    buffers = std::move(b).value();
    device = "cpu (" + std::to_string(threads) + " threads, Embree)";
    extra["resolution"] = o.resolution;
    extra["tessellate_ms"] = ref->stats().tessellate_ms;
    extra["build_ms"] = ref->stats().build_ms;
    extra["triangles"] = ref->stats().scene_triangles;
  } else {
    render::MarchOptions mo;
    mo.width = o.width;
    mo.height = o.height;
    mo.threads = o.threads;
    if (backend == "gpu") {
      Result<render::GpuRayMarcher> marcher = render::GpuRayMarcher::create(*context);
      if (!marcher.ok()) return badInput(o.input, marcher.error().message);
      prepare_ms = msSince(t0);
      const auto t1 = std::chrono::steady_clock::now();
      Result<render::RenderBuffers> b = marcher->render(*rs, camera, mo);
      if (!b.ok()) return badInput(o.input, b.error().message);
      render_ms = msSince(t1);
      buffers = std::move(b).value();
      device = context->device().name;
    } else {
      prepare_ms = msSince(t0);
      const auto t1 = std::chrono::steady_clock::now();
      Result<render::RenderBuffers> b = render::marchCpu(*rs, camera, mo);
      if (!b.ok()) return badInput(o.input, b.error().message);
      render_ms = msSince(t1);
      buffers = std::move(b).value();
      device = "cpu (" + std::to_string(threads) + " threads)";
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  Result<render::Image> image = render::composeImage(*buffers, style, {}, &camera);
  if (!image.ok()) return badInput(o.input, image.error().message);
  render_ms += msSince(t2);
  const double total_ms = msSince(t0);
  if (Status s = render::writePng(o.output, *image); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", s.error().message.c_str());
    return kExitBadInput;
  }

  if (o.json) {
    nlohmann::json j;
    j["width"] = o.width;
    j["height"] = o.height;
    j["backend"] = backend;
    j["device"] = device;
    j["ms"] = total_ms;
    j["prepare_ms"] = prepare_ms;
    j["render_ms"] = render_ms;
    j["instances"] = rs->instances.size();
    j["style"] = o.style;
    j["output"] = o.output;
    j["level"] = level_text;
    j["view"] = view_name;
    for (auto it = extra.begin(); it != extra.end(); ++it)
      j[it.key()] = it.value();
    std::cout << j.dump() << "\n";
  } else {
    std::printf("render: %s: %d x %d, %s, %s (%s), %zu instances, %.1f ms\n", o.output.c_str(),
                o.width, o.height, o.style.c_str(), backend.c_str(), device.c_str(),
                rs->instances.size(), total_ms);
  }
  return kExitOk;
}

}  // namespace

void addRenderCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<RenderCliOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render a scene or a spectrum to a PNG image");
  cmd->add_option("input", o->input, "Scene or spectrum file (.coabscene, .coab or .json)")
      ->required();
  cmd->add_option("-o,--output", o->output, "PNG image to write")->required();
  cmd->add_option("--width", o->width, "Image width in pixels (default 1280)");
  cmd->add_option("--height", o->height, "Image height in pixels (default 720)");
  cmd->add_option("--style", o->style, "shaded (default) or pen (outlines and hatching)");
  cmd->add_option("--backend", o->backend,
                  "auto (default: gpu if available, else march-cpu), gpu (Vulkan ray marcher), "
                  "march-cpu (its CPU twin) or cpu (Embree reference on a tessellation)");
  cmd->add_option("--level", o->level,
                  "Level: chosen (scene default), first, last (spectrum default) or a number");
  cmd->add_option("--view", o->view,
                  "Camera: a view the scene names, or auto (framing the scene's bounds); default: "
                  "the scene's first view, else auto");
  cmd->add_option("--resolution", o->resolution,
                  "cpu backend: tessellation cells along each geometry's longest side (256)");
  cmd->add_option("--threads", o->threads, "CPU threads (default: all)");
  cmd->add_flag("--json", o->json, "Print one JSON object (the last line)");
  cmd->callback([o, &run] { run = [o] { return runRender(*o); }; });
}

}  // namespace coab::host
