// `coabstract collection INPUTS... -o OUT.coabscene [options]`: the co-abstraction of a
// collection (paper section 4; coab/coabstraction/collection.h).
//
// INPUTS are mesh files, folders (every mesh file directly inside, sorted by name) or placement
// files (.json, collection.h: readPlacement) that name the meshes and place their instances;
// models without a placement are laid out on a grid. Spectra are cached by mesh content and
// options in --cache DIR (default: $XDG_CACHE_HOME/coabstract/spectra or
// ~/.cache/coabstract/spectra; --no-cache builds everything afresh), so adding or removing a
// model re-runs only the optimization. The scene file holds every spectrum and one instance per
// placement at the chosen level.
//
// Progress goes to stderr unless --quiet. With --json the last stdout line is one JSON object:
// models (file, levels, chosen, chamfer of the chosen level, entropy, from_cache, seconds),
// total_entropy, terms, identity_accuracy_coabstraction, identity_accuracy_full_abstraction,
// consistency, consistency_full_abstraction, mean_chamfer, bytes_scene, bytes_meshes, seconds
// (all of it), seconds_spectra (spectra and histograms, built or read from the cache),
// seconds_coabstraction (the objective, the search, the metrics and the scene), optimizer
// (method, paper_ga, generations, evaluations), relative, normalize, weights.
// Exit codes: 0 ok; 1 an input cannot be read or built, or an output cannot be written; 2 usage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coab/coabstraction/collection.h"
#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/mesh/mesh_io.h"
#include "coab/render/contact_sheet.h"
#include "commands.h"
#include "spectrum_flags.h"

namespace coab::host {

namespace {

struct CollectionCliOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string sheet;
  std::string weights = "1,1,1";
  std::string relative = coabstraction::relativeTermName(coabstraction::EntropyOptions{}.relative);
  std::string normalize =
      coabstraction::normalizationName(coabstraction::EntropyOptions{}.normalization);
  std::string search = "auto";
  std::string cache;
  bool no_cache = false;
  bool paper_ga = false;
  SpectrumFlags flags;
  bool quiet = false;
  bool json = false;
};

// The development collections' folder (scripts/fetch_data.sh): $COAB_DATA_DIR, else
// userCacheDir() / data.
std::filesystem::path defaultDataDir() {
  if (const char* dir = std::getenv("COAB_DATA_DIR"); dir && *dir) return dir;
  const std::filesystem::path cache = userCacheDir();
  return cache.empty() ? cache : cache / "data";
}

// The models named by the inputs, with their placements (empty: grid). Errors name the input.
Result<std::vector<coabstraction::CollectionInput>> expandInputs(
    const std::vector<std::string>& inputs, std::vector<implicit::SceneView>* views) {
  std::vector<coabstraction::CollectionInput> out;
  for (const std::string& input : inputs) {
    const std::filesystem::path path(input);
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      Result<std::vector<std::filesystem::path>> files = meshFilesInFolder(path);
      if (!files.ok()) return files.error();
      for (const std::filesystem::path& f : *files)
        out.push_back({f, {}});
    } else if (lowerExtension(path) == "json") {
      Result<coabstraction::PlacementFile> placed =
          coabstraction::readPlacementFile(path, defaultDataDir());
      if (!placed.ok()) return placed.error();
      for (coabstraction::CollectionInput& in : placed->models)
        out.push_back(std::move(in));
      for (implicit::SceneView& v : placed->views)
        views->push_back(std::move(v));
    } else {
      out.push_back({path, {}});
    }
  }
  if (out.size() > implicit::kMaxSceneSpectra) {
    return makeError(ErrorCode::kLimitExceeded, "over 4096 models");
  }
  return out;
}

bool parseWeights(const std::string& text, coabstraction::EntropyWeights* w) {
  double v[3];
  std::istringstream in(text);
  for (int k = 0; k < 3; ++k) {
    std::string part;
    if (!std::getline(in, part, ',')) return false;
    char* end = nullptr;
    v[k] = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v[k]) || v[k] < 0.0) return false;
  }
  std::string rest;
  if (std::getline(in, rest)) return false;
  *w = {v[0], v[1], v[2]};
  return true;
}

// Originals, full abstraction (level 1) and co-abstraction (chosen level), one column per model.
Status writeCollectionSheet(const std::vector<coabstraction::LoadedModel>& models,
                            const std::vector<int>& chosen, const std::string& path) {
  std::vector<render::SheetPanel> panels;
  const int k = static_cast<int>(models.size());
  panels.resize(static_cast<std::size_t>(3 * k));
  for (int i = 0; i < k; ++i) {
    const coabstraction::LoadedModel& m = models[static_cast<std::size_t>(i)];
    render::SheetPanel& original = panels[static_cast<std::size_t>(i)];
    Result<mesh::LoadedMesh> mesh = mesh::loadMesh(m.file);
    if (mesh.ok()) {
      original.positions = std::move(mesh->mesh.positions);
      original.triangles = std::move(mesh->mesh.triangles);
    }
    original.caption = m.file.filename().string();
    original.color = {0.62f, 0.66f, 0.72f};
    const int levels[2] = {1, chosen[static_cast<std::size_t>(i)]};
    for (int row = 0; row < 2; ++row) {
      render::SheetPanel& panel = panels[static_cast<std::size_t>((row + 1) * k + i)];
      const int level = levels[row];
      char caption[96];
      std::snprintf(caption, sizeof caption, "%s %d/%d", row == 0 ? "full" : "co-abs.", level,
                    m.data.spectrum.levelCount());
      panel.caption = caption;
      if (row == 1) panel.color = {0.45f, 0.62f, 0.80f};
      Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(m.data.spectrum, level);
      if (!g.ok()) return g.error();
      implicit::TessellationOptions to;
      to.resolution = 128;
      to.optimize = false;
      to.normals = false;
      Result<implicit::Tessellation> t = implicit::tessellate(*g, to);
      if (t.ok()) {
        implicit::applyTransform(m.data.spectrum.transform, *t);
        panel.positions = std::move(t->positions);
        panel.triangles = std::move(t->triangles);
      }
    }
  }
  render::ContactSheetOptions so;
  so.columns = k;
  so.shared_framing = false;
  so.panel_width = so.panel_height = 200;
  so.title = "originals / full abstraction (level 1) / co-abstraction (chosen level)";
  Result<render::Image> image = render::renderContactSheet(panels, so);
  if (!image.ok()) return image.error();
  return render::writePng(path, *image);
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int runCollection(const CollectionCliOptions& o) {
  using namespace coab::coabstraction;
  const auto start = std::chrono::steady_clock::now();
  CollectionOptions options;
  if (int rc = spectrumOptionsFromFlags(o.flags, "collection", &options.spectrum, &options.context);
      rc != 0) {
    return rc;
  }
  options.optimizer.seed = o.flags.seed;
  options.histograms.threads = o.flags.threads;
  options.entropy.threads = o.flags.threads;
  if (!parseWeights(o.weights, &options.entropy.weights)) {
    std::fprintf(stderr,
                 "coabstract: collection: --weights \"%s\" (three numbers >= 0, as WN,WR,WM)\n",
                 o.weights.c_str());
    return kExitUsage;
  }
  if (o.relative == "paper" || o.relative == "anchored") {
    options.entropy.relative =
        o.relative == "paper" ? RelativeTerm::kPaper : RelativeTerm::kAnchored;
  } else {
    std::fprintf(stderr, "coabstract: collection: --relative \"%s\" (use paper or anchored)\n",
                 o.relative.c_str());
    return kExitUsage;
  }
  if (o.normalize == "collection" || o.normalize == "fixed") {
    options.entropy.normalization =
        o.normalize == "fixed" ? Normalization::kFixed : Normalization::kCollection;
  } else {
    std::fprintf(stderr, "coabstract: collection: --normalize \"%s\" (use collection or fixed)\n",
                 o.normalize.c_str());
    return kExitUsage;
  }
  if (o.search == "auto") {
    options.optimizer.method = SearchMethod::kAuto;
  } else if (o.search == "genetic") {
    options.optimizer.method = SearchMethod::kGenetic;
  } else if (o.search == "exhaustive") {
    options.optimizer.method = SearchMethod::kExhaustive;
  } else {
    std::fprintf(stderr,
                 "coabstract: collection: --search \"%s\" (use auto, genetic or exhaustive)\n",
                 o.search.c_str());
    return kExitUsage;
  }
  if (o.paper_ga) {
    options.optimizer.genetic.distinct_children = false;
    options.optimizer.genetic.restarts = 0;
    options.optimizer.genetic.polish = false;
  }
  if (!o.no_cache) {
    options.cache_dir = o.cache;
    if (o.cache.empty() && !userCacheDir().empty()) options.cache_dir = userCacheDir() / "spectra";
  }

  std::vector<implicit::SceneView> views;  // of the placement files, in order
  Result<std::vector<CollectionInput>> inputs = expandInputs(o.inputs, &views);
  if (!inputs.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", inputs.error().message.c_str());
    return kExitBadInput;
  }
  std::vector<std::filesystem::path> files;
  std::vector<std::vector<Placement>> placements;
  for (const CollectionInput& in : *inputs) {
    files.push_back(in.file);
    placements.push_back(in.instances);
  }
  if (!o.quiet) {
    std::fprintf(stderr, "coabstract: collection of %zu models (cache: %s)\n", files.size(),
                 options.cache_dir.empty() ? "none" : options.cache_dir.string().c_str());
  }
  // Progress unless --quiet; cache problems always (the collection goes on without them).
  LoadProgress progress = [quiet = o.quiet](const LoadEvent& e) {
    if (quiet && e.kind != LoadEvent::Kind::kCacheRebuilt &&
        e.kind != LoadEvent::Kind::kCacheNotStored) {
      return;
    }
    switch (e.kind) {
      case LoadEvent::Kind::kCacheHit:
        std::fprintf(stderr, "  [%d/%d] from the cache: %s\n", e.model + 1, e.models,
                     e.message.c_str());
        break;
      case LoadEvent::Kind::kCacheRebuilt:
        std::fprintf(stderr, "  [%d/%d] rebuilding a bad cache entry: %s\n", e.model + 1, e.models,
                     e.message.c_str());
        break;
      case LoadEvent::Kind::kBuilding:
        std::fprintf(stderr, "  [%d/%d] building the spectrum of %s\n", e.model + 1, e.models,
                     e.message.c_str());
        break;
      case LoadEvent::Kind::kCacheNotStored:
        std::fprintf(stderr, "  [%d/%d] warning: not cached: %s\n", e.model + 1, e.models,
                     e.message.c_str());
        break;
      case LoadEvent::Kind::kLevel:
        std::fprintf(stderr, "        %s\n", e.message.c_str());
        break;
      case LoadEvent::Kind::kBuilt:
        break;
    }
  };
  const auto load_start = std::chrono::steady_clock::now();
  Result<std::vector<LoadedModel>> loaded = loadModels(files, options, progress);
  const double load_seconds = secondsSince(load_start);
  if (!loaded.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", loaded.error().message.c_str());
    return loaded.error().code == ErrorCode::kInvalidArgument ? kExitUsage : kExitBadInput;
  }
  std::vector<ModelData> data;
  for (const LoadedModel& m : *loaded)
    data.push_back(m.data);
  const auto coabstract_start = std::chrono::steady_clock::now();
  Result<CollectionResult> result = coabstract(data, placements, options, views);
  const double coabstract_seconds = secondsSince(coabstract_start);
  if (!result.ok()) {
    std::fprintf(stderr, "coabstract: collection: %s\n", result.error().message.c_str());
    return result.error().code == ErrorCode::kInvalidArgument ? kExitUsage : kExitBadInput;
  }
  const implicit::Encoding encoding =
      lowerExtension(o.output) == "json" ? implicit::Encoding::kJson : implicit::Encoding::kBinary;
  if (Status s = implicit::writeScene(o.output, result->scene, encoding); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", s.error().message.c_str());
    return kExitBadInput;
  }
  if (!o.sheet.empty()) {
    if (Status s = writeCollectionSheet(*loaded, result->chosen, o.sheet); !s.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.sheet.c_str(), s.error().message.c_str());
      return kExitBadInput;
    }
  }
  const double elapsed = secondsSince(start);
  const CollectionMetrics& m = result->metrics;
  if (!o.quiet) {
    std::fprintf(stderr, "coabstract: chosen levels:");
    for (std::size_t i = 0; i < result->chosen.size(); ++i) {
      std::fprintf(stderr, " %d/%d", result->chosen[i], data[i].spectrum.levelCount());
    }
    std::fprintf(stderr,
                 "\ncoabstract: identity %.2f (full abstraction %.2f), consistency %.2f nats, "
                 "scene %llu bytes for %llu bytes of meshes; wrote %s in %.2f s\n",
                 m.identity_accuracy_coabstraction, m.identity_accuracy_full_abstraction,
                 m.consistency, static_cast<unsigned long long>(m.bytes_scene),
                 static_cast<unsigned long long>(m.bytes_meshes), o.output.c_str(), elapsed);
  }
  if (o.json) {
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    nlohmann::json j;
    j["output"] = o.output;
    j["models"] = nlohmann::json::array();
    for (std::size_t i = 0; i < loaded->size(); ++i) {
      const LoadedModel& lm = (*loaded)[i];
      const CachedLevel& c = lm.data.levels[static_cast<std::size_t>(result->chosen[i]) - 1];
      j["models"].push_back({{"file", lm.file.string()},
                             {"levels", lm.data.spectrum.levelCount()},
                             {"chosen", result->chosen[i]},
                             {"chamfer", c.chamfer < 0.0 ? nlohmann::json() : num(c.chamfer)},
                             {"entropy", num(c.entropy)},
                             {"from_cache", lm.from_cache},
                             {"seconds", num(lm.seconds)}});
    }
    const EntropyTerms& t = result->terms;
    j["total_entropy"] = num(t.total);
    j["terms"] = {{"individual", num(t.individual)},
                  {"relative", num(t.relative)},
                  {"mutual", num(t.mutual)},
                  {"individual_normalized", num(t.individual_normalized)},
                  {"relative_normalized", num(t.relative_normalized)},
                  {"mutual_normalized", num(t.mutual_normalized)}};
    j["identity_accuracy_coabstraction"] = m.identity_accuracy_coabstraction;
    j["identity_accuracy_full_abstraction"] = m.identity_accuracy_full_abstraction;
    j["consistency"] = num(m.consistency);
    j["consistency_full_abstraction"] = num(m.consistency_full_abstraction);
    j["mean_chamfer"] = m.mean_chamfer < 0.0 ? nlohmann::json() : num(m.mean_chamfer);
    j["bytes_scene"] = m.bytes_scene;
    j["bytes_meshes"] = m.bytes_meshes;
    j["seconds"] = elapsed;
    j["seconds_spectra"] = load_seconds;
    j["seconds_coabstraction"] = coabstract_seconds;
    j["optimizer"] = {{"method", searchMethodName(result->optimizer.method)},
                      {"paper_ga", o.paper_ga},
                      {"generations", result->optimizer.generations},
                      {"evaluations", result->optimizer.evaluations}};
    j["relative"] = relativeTermName(options.entropy.relative);
    j["normalize"] = normalizationName(options.entropy.normalization);
    j["weights"] = {options.entropy.weights.individual, options.entropy.weights.relative,
                    options.entropy.weights.mutual};
    std::printf("%s\n", j.dump().c_str());
  }
  return kExitOk;
}

}  // namespace

void addCollectionCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<CollectionCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "collection", "Co-abstract a collection: one level per model, written as an implicit scene");
  cmd->add_option("inputs", o->inputs, "Mesh files, folders of them, or placement files (.json)")
      ->required();
  cmd->add_option("-o,--output", o->output, "Scene file to write (.coabscene, or .json)")
      ->required();
  cmd->add_option("--sheet", o->sheet,
                  "Also write a PNG contact sheet: originals, full abstraction, co-abstraction");
  cmd->add_option("--weights", o->weights, "Weights WN,WR,WM of eq. 5 (default 1,1,1)");
  cmd->add_option("--relative", o->relative, "Relative term: anchored (default) or paper (eq. 7)");
  cmd->add_option("--normalize", o->normalize,
                  "Term normalization: fixed (collection-independent scales, default) or "
                  "collection (range over all choices, the paper's)");
  cmd->add_option("--search", o->search,
                  "auto (exhaustive up to 10^6 combinations, default), genetic or exhaustive");
  cmd->add_flag("--paper-ga", o->paper_ga,
                "Genetic search exactly as the paper gives it (no restarts, no polish)");
  cmd->add_option("--cache", o->cache,
                  "Spectrum cache folder (default $XDG_CACHE_HOME/coabstract/spectra)");
  cmd->add_flag("--no-cache", o->no_cache, "Build every spectrum afresh and store nothing");
  addSpectrumFlags(cmd, o->flags);
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--json", o->json, "Print a JSON report (last line)");
  cmd->callback([o, &run] { run = [o] { return runCollection(*o); }; });
}

}  // namespace coab::host
