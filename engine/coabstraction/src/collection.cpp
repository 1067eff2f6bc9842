// The collection pipeline (collection.h): model data, the cache, placement, the objective and the
// search, the metrics and the scene.
#include "coab/coabstraction/collection.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <glm/geometric.hpp>

#include "coab/coabstraction/metrics.h"
#include "coab/core/file_io.h"
#include "coab/core/strict_json.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/mesh/mesh_io.h"

namespace coab::coabstraction {

namespace {

constexpr double kGridSpacing = 1.25;  // cell size of the grid layout, in unit-diagonal models
constexpr std::uint64_t kMaxPlacementBytes = std::uint64_t{64} << 20;
constexpr int kMaxPlacementDepth = 16;
constexpr double kMaxPlacementScale = 1e6;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

Result<double> readNumber(const nlohmann::json& v, const std::string& path) {
  if (!v.is_number()) {
    return jsonErrorAt(path, std::string("expected a number, found ") + v.type_name());
  }
  const double d = v.get<double>();
  if (!std::isfinite(d)) return jsonErrorAt(path, "number is not finite");
  return d;
}

Result<glm::dvec3> readVec3(const nlohmann::json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 3) return jsonErrorAt(path, "expected an array of 3 numbers");
  glm::dvec3 out(0.0);
  for (int k = 0; k < 3; ++k) {
    Result<double> c =
        readNumber(v[static_cast<std::size_t>(k)], path + "[" + std::to_string(k) + "]");
    if (!c.ok()) return c.error();
    out[k] = *c;
  }
  return out;
}

// Rodrigues' rotation matrix of `degrees` about the unit `axis` (columns: images of x, y, z).
glm::dmat3 axisAngle(const glm::dvec3& axis, double degrees) {
  const double a = degrees * (3.14159265358979323846 / 180.0);
  const double c = std::cos(a);
  const double s = std::sin(a);
  const double t = 1.0 - c;
  const double x = axis.x, y = axis.y, z = axis.z;
  glm::dmat3 r;
  r[0] = {t * x * x + c, t * x * y + s * z, t * x * z - s * y};
  r[1] = {t * x * y - s * z, t * y * y + c, t * y * z + s * x};
  r[2] = {t * x * z + s * y, t * y * z - s * x, t * z * z + c};
  return r;
}

Result<Placement> readInstance(const nlohmann::json& v, const std::string& path) {
  COAB_TRY(expectJsonObject(v, path));
  COAB_TRY(checkJsonMembers(v, path, {"translation", "scale", "rotation"}));
  Placement p;
  Result<const nlohmann::json*> t = jsonMember(v, "translation", path, true);
  if (!t.ok()) return t.error();
  Result<glm::dvec3> translation = readVec3(**t, path + ".translation");
  if (!translation.ok()) return translation.error();
  p.translation = *translation;
  if (glm::length(p.translation) > implicit::kMaxModelOffset) {
    return jsonErrorAt(path + ".translation", "beyond the scene bounds");
  }
  Result<const nlohmann::json*> scale = jsonMember(v, "scale", path, false);
  if (!scale.ok()) return scale.error();
  if (*scale) {
    Result<double> s = readNumber(**scale, path + ".scale");
    if (!s.ok()) return s.error();
    if (!(*s > 0.0) || *s > kMaxPlacementScale) {
      return jsonErrorAt(path + ".scale", "must be in (0, 1e6]");
    }
    p.scale = *s;
  }
  Result<const nlohmann::json*> rotation = jsonMember(v, "rotation", path, false);
  if (!rotation.ok()) return rotation.error();
  if (*rotation) {
    const std::string rpath = path + ".rotation";
    COAB_TRY(expectJsonObject(**rotation, rpath));
    COAB_TRY(checkJsonMembers(**rotation, rpath, {"axis", "degrees"}));
    Result<const nlohmann::json*> axis_member = jsonMember(**rotation, "axis", rpath, true);
    if (!axis_member.ok()) return axis_member.error();
    Result<glm::dvec3> axis = readVec3(**axis_member, rpath + ".axis");
    if (!axis.ok()) return axis.error();
    const double length = glm::length(*axis);
    if (!(length > 1e-9) || !std::isfinite(length)) {
      return jsonErrorAt(rpath + ".axis", "must not be zero");
    }
    Result<const nlohmann::json*> degrees_member = jsonMember(**rotation, "degrees", rpath, true);
    if (!degrees_member.ok()) return degrees_member.error();
    Result<double> degrees = readNumber(**degrees_member, rpath + ".degrees");
    if (!degrees.ok()) return degrees.error();
    if (std::abs(*degrees) > 1e6) return jsonErrorAt(rpath + ".degrees", "out of range");
    p.rotation = axisAngle(*axis / length, *degrees);
  }
  return p;
}

// One view of a placement file: the members' types here, their rules (implicit::sceneViewProblem,
// the rules of a scene's views) named by member.
Result<implicit::SceneView> readView(const nlohmann::json& v, const std::string& path) {
  COAB_TRY(expectJsonObject(v, path));
  COAB_TRY(checkJsonMembers(v, path, {"name", "eye", "target", "up", "fov_y_degrees"}));
  implicit::SceneView view;
  Result<const nlohmann::json*> name = jsonMember(v, "name", path, true);
  if (!name.ok()) return name.error();
  if (!(*name)->is_string()) {
    return jsonErrorAt(path + ".name",
                       std::string("expected a string, found ") + (*name)->type_name());
  }
  view.name = (*name)->get<std::string>();
  const auto vec = [&](const char* member, bool required, glm::dvec3& out) -> Status {
    Result<const nlohmann::json*> m = jsonMember(v, member, path, required);
    if (!m.ok()) return m.error();
    if (!*m) return Status::Ok();
    Result<glm::dvec3> value = readVec3(**m, path + "." + member);
    if (!value.ok()) return value.error();
    out = *value;
    return Status::Ok();
  };
  COAB_TRY(vec("eye", true, view.eye));
  COAB_TRY(vec("target", true, view.target));
  COAB_TRY(vec("up", false, view.up));
  Result<const nlohmann::json*> fov = jsonMember(v, "fov_y_degrees", path, false);
  if (!fov.ok()) return fov.error();
  if (*fov) {
    Result<double> degrees = readNumber(**fov, path + ".fov_y_degrees");
    if (!degrees.ok()) return degrees.error();
    view.fov_y_degrees = *degrees;
  }
  if (std::optional<implicit::SceneViewProblem> p = implicit::sceneViewProblem(view)) {
    return jsonErrorAt(path + "." + p->member, p->message);
  }
  return view;
}

}  // namespace

Result<std::vector<CollectionInput>> readPlacement(const std::filesystem::path& path,
                                                   const std::filesystem::path& data_dir) {
  Result<PlacementFile> file = readPlacementFile(path, data_dir);
  if (!file.ok()) return file.error();
  return std::move(file->models);
}

Result<PlacementFile> readPlacementFile(const std::filesystem::path& path,
                                        const std::filesystem::path& data_dir) {
  Result<std::string> text = readFile(path, kMaxPlacementBytes);
  if (!text.ok()) return text.error();
  auto fail = [&path](const Error& e) {
    return makeError(e.code, path.string() + ": " + e.message);
  };
  Result<nlohmann::json> root = parseStrictJson(*text, kMaxPlacementBytes, kMaxPlacementDepth);
  if (!root.ok()) return fail(root.error());
  const std::string top = "placement";
  if (Status s = expectJsonObject(*root, top); !s.ok()) return fail(s.error());
  if (Status s = checkJsonMembers(*root, top, {"format", "version", "models", "views"}); !s.ok()) {
    return fail(s.error());
  }
  Result<const nlohmann::json*> format = jsonMember(*root, "format", top, true);
  if (!format.ok()) return fail(format.error());
  if (!(*format)->is_string() || (*format)->get<std::string>() != "coab-placement") {
    return fail(jsonErrorAt(top + ".format", "must be \"coab-placement\""));
  }
  Result<const nlohmann::json*> version = jsonMember(*root, "version", top, true);
  if (!version.ok()) return fail(version.error());
  if (!(*version)->is_number_integer() || (*version)->get<std::int64_t>() != 1) {
    return fail(jsonErrorAt(top + ".version", "must be 1"));
  }
  Result<const nlohmann::json*> models = jsonMember(*root, "models", top, true);
  if (!models.ok()) return fail(models.error());
  if (!(*models)->is_array() || (*models)->empty() ||
      (*models)->size() > implicit::kMaxSceneSpectra) {
    return fail(jsonErrorAt(top + ".models", "expected an array of 1..4096 models"));
  }
  PlacementFile file_content;
  std::vector<CollectionInput>& out = file_content.models;
  std::size_t instances = 0;
  const std::filesystem::path base = path.parent_path();
  for (std::size_t i = 0; i < (*models)->size(); ++i) {
    const nlohmann::json& m = (**models)[i];
    const std::string mpath = top + ".models[" + std::to_string(i) + "]";
    if (Status s = expectJsonObject(m, mpath); !s.ok()) return fail(s.error());
    if (Status s = checkJsonMembers(m, mpath, {"file", "instances"}); !s.ok()) {
      return fail(s.error());
    }
    Result<const nlohmann::json*> file = jsonMember(m, "file", mpath, true);
    if (!file.ok()) return fail(file.error());
    if (!(*file)->is_string() || (*file)->get<std::string>().empty()) {
      return fail(jsonErrorAt(mpath + ".file", "expected a file name"));
    }
    Result<const nlohmann::json*> list = jsonMember(m, "instances", mpath, true);
    if (!list.ok()) return fail(list.error());
    if (!(*list)->is_array() || (*list)->empty()) {
      return fail(jsonErrorAt(mpath + ".instances", "expected a non-empty array"));
    }
    instances += (*list)->size();
    if (instances > implicit::kMaxSceneInstances) {
      return fail(jsonErrorAt(mpath + ".instances", "over 10^6 instances in all"));
    }
    CollectionInput input;
    const std::string name = (*file)->get<std::string>();
    constexpr std::string_view kDataPrefix = "data:";
    if (name.rfind(kDataPrefix, 0) == 0) {
      if (data_dir.empty()) {
        return fail(jsonErrorAt(mpath + ".file", "\"" + name +
                                                     "\" names the development data, and no "
                                                     "data folder is set"));
      }
      input.file = data_dir / name.substr(kDataPrefix.size());
    } else {
      const std::filesystem::path file_path(name);
      input.file = file_path.is_absolute() ? file_path : base / file_path;
    }
    for (std::size_t k = 0; k < (*list)->size(); ++k) {
      Result<Placement> p =
          readInstance((**list)[k], mpath + ".instances[" + std::to_string(k) + "]");
      if (!p.ok()) return fail(p.error());
      input.instances.push_back(*p);
    }
    out.push_back(std::move(input));
  }
  Result<const nlohmann::json*> views = jsonMember(*root, "views", top, false);
  if (!views.ok()) return fail(views.error());
  if (*views) {
    if (!(*views)->is_array() || (*views)->size() > implicit::kMaxSceneViews) {
      return fail(jsonErrorAt(top + ".views", "expected an array of at most 256 views"));
    }
    for (std::size_t i = 0; i < (*views)->size(); ++i) {
      const std::string vpath = top + ".views[" + std::to_string(i) + "]";
      Result<implicit::SceneView> view = readView((**views)[i], vpath);
      if (!view.ok()) return fail(view.error());
      if (const int k = implicit::findSceneView(file_content.views, view->name); k >= 0) {
        return fail(jsonErrorAt(
            vpath + ".name",
            "\"" + view->name + "\" is also the name of views[" + std::to_string(k) + "]"));
      }
      file_content.views.push_back(std::move(*view));
    }
  }
  return file_content;
}

std::vector<Placement> gridPlacement(std::span<const implicit::Spectrum> spectra) {
  const int k = static_cast<int>(spectra.size());
  const int columns = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(k)))));
  std::vector<Placement> out;
  out.reserve(spectra.size());
  for (int i = 0; i < k; ++i) {
    const implicit::Spectrum& s = spectra[static_cast<std::size_t>(i)];
    const int column = i % columns;
    const int row = i / columns;
    Placement p;
    p.scale = 1.0 / s.transform.scale;  // frame diagonal 1 -> world diagonal 1
    const glm::dvec3 cell(kGridSpacing * (column - 0.5 * (columns - 1)), 0.0, kGridSpacing * row);
    // world = p.scale * model + t = frame + p.scale * offset + t.
    p.translation = cell - p.scale * s.transform.offset;
    p.translation.y = -s.bbox.min.y - p.scale * s.transform.offset.y;
    out.push_back(p);
  }
  return out;
}

Result<ModelData> modelData(const std::filesystem::path& file, const CollectionOptions& options,
                            const abstraction::SpectrumProgress& progress) {
  Result<mesh::LoadedMesh> loaded = mesh::loadMesh(file);
  if (!loaded.ok()) return loaded.error();
  abstraction::SpectrumReport report;
  Result<implicit::Spectrum> built = abstraction::buildSpectrum(loaded->mesh, options.spectrum,
                                                                &report, progress, options.context);
  if (!built.ok())
    return makeError(built.error().code, file.string() + ": " + built.error().message);
  built->source = file.filename().string();
  if (!implicit::isValidUtf8(built->source) || built->source.size() > implicit::kMaxSourceBytes) {
    built->source.clear();
  }
  // Through the file encoding, so that a model built now and one read from the cache are the
  // same bits.
  Result<std::string> bytes = implicit::encodeSpectrum(*built, implicit::Encoding::kBinary);
  if (!bytes.ok()) return bytes.error();
  Result<implicit::Spectrum> spectrum = implicit::decodeSpectrumBinary(*bytes);
  if (!spectrum.ok()) return spectrum.error();

  ModelData data;
  std::error_code ec;
  data.source_bytes = std::filesystem::file_size(file, ec);
  if (ec) data.source_bytes = 0;
  Result<AdHistogram> original =
      meshAdHistogram(loaded->mesh, spectrum->transform, options.histograms);
  if (!original.ok()) {
    return makeError(original.error().code,
                     file.string() + ": histogram of the original: " + original.error().message);
  }
  data.original = std::move(*original);
  for (int level = 1; level <= spectrum->levelCount(); ++level) {
    Result<AdHistogram> h = levelAdHistogram(*spectrum, level, options.histograms);
    if (!h.ok()) {
      return makeError(h.error().code, file.string() + ": histogram of level " +
                                           std::to_string(level) + ": " + h.error().message);
    }
    const abstraction::LevelReport& r = report.levels[static_cast<std::size_t>(level) - 1];
    CachedLevel l;
    l.entropy = r.entropy;
    l.volume = r.volume;
    l.chamfer = r.chamfer;
    l.hausdorff95 = r.hausdorff95;
    l.histogram = std::move(*h);
    data.levels.push_back(std::move(l));
  }
  data.spectrum = std::move(*spectrum);
  return data;
}

Result<std::vector<LoadedModel>> loadModels(std::span<const std::filesystem::path> files,
                                            const CollectionOptions& options,
                                            const LoadProgress& progress) {
  const int count = static_cast<int>(files.size());
  auto emit = [&](LoadEvent::Kind kind, int model, std::string message) {
    if (progress) progress(LoadEvent{kind, model, count, std::move(message)});
  };
  std::optional<SpectrumCache> cache;
  if (!options.cache_dir.empty()) cache.emplace(options.cache_dir);
  std::vector<LoadedModel> out;
  for (int i = 0; i < count; ++i) {
    const std::filesystem::path& file = files[static_cast<std::size_t>(i)];
    LoadedModel model;
    model.file = file;
    ContentHash key{};
    if (cache) {
      Result<std::string> bytes = readFile(file);
      if (!bytes.ok()) return bytes.error();
      key = cacheKey(*bytes, options.spectrum, options.histograms);
      Result<std::optional<ModelData>> hit = cache->load(key);
      if (hit.ok() && hit->has_value()) {
        model.data = std::move(**hit);
        model.from_cache = true;
        emit(LoadEvent::Kind::kCacheHit, i, cache->entryPath(key).string());
        out.push_back(std::move(model));
        continue;
      }
      if (!hit.ok()) emit(LoadEvent::Kind::kCacheRebuilt, i, hit.error().message);
    }
    emit(LoadEvent::Kind::kBuilding, i, file.string());
    abstraction::SpectrumProgress level_progress;
    if (progress) {
      level_progress = [&](int level, int iteration, const abstraction::SpectrumReport& r) {
        if (iteration >= 0 || r.levels.empty()) return;
        const abstraction::LevelReport& l = r.levels.back();
        char line[160];
        std::snprintf(line, sizeof line, "level %d: %s, %d candidates, chamfer %.4f, %.2f s", level,
                      l.construction.c_str(), l.candidates, l.chamfer, l.seconds);
        emit(LoadEvent::Kind::kLevel, i, line);
      };
    }
    const auto start = std::chrono::steady_clock::now();
    Result<ModelData> data = modelData(file, options, level_progress);
    if (!data.ok()) return data.error();
    model.seconds = seconds(start);
    model.data = std::move(*data);
    if (cache) {
      if (Status stored = cache->store(key, model.data); !stored.ok()) {
        emit(LoadEvent::Kind::kCacheNotStored, i, stored.error().message);
      }
    }
    emit(LoadEvent::Kind::kBuilt, i, file.string());
    out.push_back(std::move(model));
  }
  return out;
}

std::vector<ModelEntropyInput> entropyInputs(std::span<const ModelData> models) {
  std::vector<ModelEntropyInput> inputs;
  inputs.reserve(models.size());
  for (const ModelData& m : models) {
    ModelEntropyInput in;
    for (const CachedLevel& l : m.levels) {
      in.individual.push_back(l.entropy);
      in.histograms.push_back(l.histogram);
    }
    in.original = m.original;
    inputs.push_back(std::move(in));
  }
  return inputs;
}

Result<CollectionResult> coabstract(std::span<const ModelData> models,
                                    std::span<const std::vector<Placement>> placements,
                                    const CollectionOptions& options,
                                    std::span<const implicit::SceneView> views) {
  if (models.empty()) return makeError(ErrorCode::kInvalidArgument, "a collection needs a model");
  const std::vector<ModelEntropyInput> inputs = entropyInputs(models);
  Result<CoabstractionObjective> objective = CoabstractionObjective::build(inputs, options.entropy);
  if (!objective.ok()) return objective.error();
  Result<OptimizerResult> search = optimizeLevels(*objective, options.optimizer);
  if (!search.ok()) return search.error();

  CollectionResult result;
  result.chosen = search->levels;
  result.optimizer = *search;
  result.terms = objective->terms(result.chosen);

  // Metrics (DESIGN.md section 9).
  std::vector<AdHistogram> chosen_h, full_h, originals;
  std::vector<double> chosen_e, full_e;
  CollectionMetrics& m = result.metrics;
  double chamfer_sum = 0.0;
  bool chamfer_known = true;
  for (std::size_t i = 0; i < models.size(); ++i) {
    const CachedLevel& c = models[i].levels[static_cast<std::size_t>(result.chosen[i]) - 1];
    chosen_h.push_back(c.histogram);
    chosen_e.push_back(c.entropy);
    full_h.push_back(models[i].levels.front().histogram);
    full_e.push_back(models[i].levels.front().entropy);
    originals.push_back(models[i].original);
    chamfer_known = chamfer_known && c.chamfer >= 0.0;
    chamfer_sum += c.chamfer;
    m.max_chamfer = std::max(m.max_chamfer, c.chamfer);
    m.bytes_meshes += models[i].source_bytes;
  }
  m.identity_accuracy_coabstraction = identityAccuracy(chosen_h, originals);
  m.identity_accuracy_full_abstraction = identityAccuracy(full_h, originals);
  m.consistency = standardDeviation(chosen_e);
  m.consistency_full_abstraction = standardDeviation(full_e);
  if (chamfer_known) {
    m.mean_chamfer = chamfer_sum / static_cast<double>(models.size());
  } else {
    m.mean_chamfer = m.max_chamfer = -1.0;
  }

  // The scene: every spectrum, the instances at the chosen levels.
  implicit::Scene& scene = result.scene;
  std::vector<implicit::Spectrum> grid_models;
  for (const ModelData& d : models)
    scene.spectra.push_back(d.spectrum);
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (i >= placements.size() || placements[i].empty()) grid_models.push_back(models[i].spectrum);
  }
  const std::vector<Placement> grid = gridPlacement(grid_models);
  std::size_t next_grid = 0;
  for (std::size_t i = 0; i < models.size(); ++i) {
    std::vector<Placement> own;
    if (i < placements.size() && !placements[i].empty()) {
      own = placements[i];
    } else {
      own.push_back(grid[next_grid++]);
    }
    for (const Placement& p : own) {
      implicit::SceneInstance instance;
      instance.spectrum = static_cast<std::uint32_t>(i);
      instance.level = result.chosen[i];
      instance.scale = p.scale;
      instance.rotation = p.rotation;
      instance.translation = p.translation;
      scene.instances.push_back(instance);
    }
  }
  scene.views.assign(views.begin(), views.end());
  implicit::quantizeToFloat32(scene);
  if (Status s = implicit::validateScene(scene); !s.ok()) {
    return makeError(ErrorCode::kInvalidArgument, "the scene: " + s.error().message);
  }
  Result<std::string> bytes = implicit::encodeScene(scene, implicit::Encoding::kBinary);
  if (!bytes.ok()) return bytes.error();
  m.bytes_scene = bytes->size();
  return result;
}

}  // namespace coab::coabstraction
