// The collection pipeline (collection.h): cache behaviour, scenes, placement files, metrics.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abstraction/spectrum_test_meshes.h"
#include "coab/coabstraction/collection.h"
#include "coab/coabstraction/metrics.h"
#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/mesh/mesh_writer.h"

namespace coab::coabstraction {
namespace {

using abstraction::testing::addBox;

std::filesystem::path freshDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void writeObj(const std::filesystem::path& path, const mesh::RawMesh& raw) {
  mesh::MeshView view;
  view.positions = raw.positions;
  view.triangles = raw.triangles;
  ASSERT_TRUE(mesh::writeMesh(path, view, mesh::MeshFormat::kObj).ok());
}

// Three small models whose spectra take a fraction of a second: an L, a T and a plain box.
std::vector<std::filesystem::path> writeModels(const std::filesystem::path& dir) {
  mesh::RawMesh l, t, box;
  addBox(l, {0, 0, 0}, {2.0f, 0.4f, 0.4f});
  addBox(l, {0, 0.4f, 0}, {0.4f, 1.6f, 0.4f});
  addBox(t, {0, 1.2f, 0}, {2.0f, 1.6f, 0.4f});
  addBox(t, {0.8f, 0, 0}, {1.2f, 1.2f, 0.4f});
  addBox(box, {0, 0, 0}, {1.0f, 0.5f, 0.7f});
  std::vector<std::filesystem::path> files = {dir / "l.obj", dir / "t.obj", dir / "box.obj"};
  writeObj(files[0], l);
  writeObj(files[1], t);
  writeObj(files[2], box);
  return files;
}

CollectionOptions smallCollectionOptions(const std::filesystem::path& cache) {
  CollectionOptions o;
  o.spectrum = abstraction::testing::smallOptions();
  o.histograms.samples = 512;
  o.histograms.resolution = 48;
  o.cache_dir = cache;
  return o;
}

std::string sceneBytes(const CollectionResult& r) {
  return *implicit::encodeScene(r.scene, implicit::Encoding::kBinary);
}

TEST(Collection, CachedRunGivesTheFreshRunsScene) {
  const std::filesystem::path dir = freshDir("coab_collection_cache");
  const std::vector<std::filesystem::path> files = writeModels(dir);
  const CollectionOptions options = smallCollectionOptions(dir / "cache");

  int built = 0, hits = 0;
  auto count = [&](const LoadEvent& e) {
    built += e.kind == LoadEvent::Kind::kBuilt;
    hits += e.kind == LoadEvent::Kind::kCacheHit;
  };
  Result<std::vector<LoadedModel>> fresh = loadModels(files, options, count);
  ASSERT_TRUE(fresh.ok()) << fresh.error().message;
  EXPECT_EQ(built, 3);
  EXPECT_EQ(hits, 0);
  Result<std::vector<LoadedModel>> cached = loadModels(files, options, count);
  ASSERT_TRUE(cached.ok()) << cached.error().message;
  EXPECT_EQ(built, 3);  // nothing rebuilt
  EXPECT_EQ(hits, 3);
  for (const LoadedModel& m : *cached)
    EXPECT_TRUE(m.from_cache);

  std::vector<ModelData> a, b;
  for (std::size_t i = 0; i < 3; ++i) {
    a.push_back((*fresh)[i].data);
    b.push_back((*cached)[i].data);
    // The model built now went through the file encoding (collection.cpp), so the cache gives
    // back exactly its histograms and level data.
    ASSERT_EQ(a[i].levels.size(), b[i].levels.size());
    for (std::size_t l = 0; l < a[i].levels.size(); ++l) {
      EXPECT_EQ(a[i].levels[l].histogram.bins, b[i].levels[l].histogram.bins);
      EXPECT_EQ(a[i].levels[l].entropy, b[i].levels[l].entropy);
    }
  }
  Result<CollectionResult> ra = coabstract(a, {}, options);
  Result<CollectionResult> rb = coabstract(b, {}, options);
  ASSERT_TRUE(ra.ok()) << ra.error().message;
  ASSERT_TRUE(rb.ok()) << rb.error().message;
  EXPECT_EQ(ra->chosen, rb->chosen);
  EXPECT_EQ(sceneBytes(*ra), sceneBytes(*rb));

  // Removing a model re-runs only the optimization: the two left come from the cache.
  hits = 0;
  built = 0;
  const std::vector<std::filesystem::path> two = {files[0], files[2]};
  ASSERT_TRUE(loadModels(two, options, count).ok());
  EXPECT_EQ(hits, 2);
  EXPECT_EQ(built, 0);
  std::filesystem::remove_all(dir);
}

TEST(Collection, CorruptedOrStaleEntriesAreRebuilt) {
  const std::filesystem::path dir = freshDir("coab_collection_corrupt");
  const std::vector<std::filesystem::path> files = writeModels(dir);
  const std::vector<std::filesystem::path> one = {files[0]};
  CollectionOptions options = smallCollectionOptions(dir / "cache");
  ASSERT_TRUE(loadModels(one, options).ok());
  const SpectrumCache cache(options.cache_dir);
  const ContentHash key = cacheKey(*readFile(files[0]), options.spectrum, options.histograms);
  std::string bytes = *readFile(cache.entryPath(key));
  bytes[bytes.size() - 5] = static_cast<char>(bytes[bytes.size() - 5] ^ 0x55);
  ASSERT_TRUE(writeFileAtomic(cache.entryPath(key), bytes).ok());

  std::vector<LoadEvent> events;
  Result<std::vector<LoadedModel>> again =
      loadModels(one, options, [&](const LoadEvent& e) { events.push_back(e); });
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_FALSE((*again)[0].from_cache);
  bool rebuilt = false;
  for (const LoadEvent& e : events)
    rebuilt = rebuilt || (e.kind == LoadEvent::Kind::kCacheRebuilt &&
                          e.message.find("checksum") != std::string::npos);
  EXPECT_TRUE(rebuilt);
  // The entry was replaced by a good one.
  Result<std::optional<ModelData>> reread = cache.load(key);
  ASSERT_TRUE(reread.ok()) << reread.error().message;
  EXPECT_TRUE(reread->has_value());

  // Another seed is another key: built afresh, not served from the first entry.
  options.spectrum.seed = 99;
  events.clear();
  ASSERT_TRUE(loadModels(one, options, [&](const LoadEvent& e) { events.push_back(e); }).ok());
  bool hit = false;
  for (const LoadEvent& e : events)
    hit = hit || e.kind == LoadEvent::Kind::kCacheHit;
  EXPECT_FALSE(hit);
  std::filesystem::remove_all(dir);
}

TEST(Collection, ACacheThatCannotBeWrittenIsAWarning) {
  const std::filesystem::path dir = freshDir("coab_collection_unwritable");
  const std::vector<std::filesystem::path> files = writeModels(dir);
  // The cache "folder" is a regular file: creating it fails whoever runs the test (root too).
  std::ofstream(dir / "not_a_folder") << "x";
  const CollectionOptions options = smallCollectionOptions(dir / "not_a_folder");
  std::vector<LoadEvent> events;
  const std::vector<std::filesystem::path> one = {files[2]};
  Result<std::vector<LoadedModel>> loaded =
      loadModels(one, options, [&](const LoadEvent& e) { events.push_back(e); });
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->size(), 1u);
  bool warned = false;
  for (const LoadEvent& e : events)
    warned = warned || e.kind == LoadEvent::Kind::kCacheNotStored;
  EXPECT_TRUE(warned);
  std::filesystem::remove_all(dir);
}

TEST(Collection, SceneHoldsEveryModelAtItsChosenLevelOnTheGrid) {
  const std::filesystem::path dir = freshDir("coab_collection_scene");
  const std::vector<std::filesystem::path> files = writeModels(dir);
  const CollectionOptions options = smallCollectionOptions({});
  Result<std::vector<LoadedModel>> loaded = loadModels(files, options);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  std::vector<ModelData> data;
  for (const LoadedModel& m : *loaded)
    data.push_back(m.data);
  Result<CollectionResult> r = coabstract(data, {}, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->scene.spectra.size(), 3u);
  ASSERT_EQ(r->scene.instances.size(), 3u);
  EXPECT_TRUE(implicit::validateScene(r->scene).ok());
  for (std::size_t i = 0; i < 3; ++i) {
    const implicit::SceneInstance& in = r->scene.instances[i];
    EXPECT_EQ(in.spectrum, i);
    EXPECT_EQ(in.level, r->chosen[i]);
    EXPECT_GE(in.level, 1);
    EXPECT_LE(in.level, data[i].spectrum.levelCount());
    // Grid placement: the model's box, mapped to the world, has diagonal 1 and stands on y = 0.
    const implicit::Spectrum& s = data[i].spectrum;
    auto world = [&](const glm::dvec3& frame) {
      return in.scale * (in.rotation * s.transform.apply(frame)) + in.translation;
    };
    const glm::dvec3 lo = world(s.bbox.min), hi = world(s.bbox.max);
    EXPECT_NEAR(glm::length(hi - lo), 1.0, 1e-5);
    EXPECT_NEAR(lo.y, 0.0, 1e-5);
  }
  // The metrics are fractions and sizes of what was written.
  EXPECT_GE(r->metrics.identity_accuracy_coabstraction, 0.0);
  EXPECT_LE(r->metrics.identity_accuracy_coabstraction, 1.0);
  EXPECT_EQ(r->metrics.bytes_scene, sceneBytes(*r).size());
  std::uint64_t mesh_bytes = 0;
  for (const auto& f : files)
    mesh_bytes += std::filesystem::file_size(f);
  EXPECT_EQ(r->metrics.bytes_meshes, mesh_bytes);

  // Placements: model 0 placed twice by hand, the others on the grid as before. Instances follow
  // the models' order, each at its model's chosen level; the grid cells of models 1 and 2 are
  // those of a two-model grid now (placed models take no cell).
  Placement a, b;
  a.translation = {5.0, 0.0, 0.0};
  b.scale = 2.0;
  b.translation = {-5.0, 1.0, 0.0};
  const std::vector<std::vector<Placement>> placements = {{a, b}, {}, {}};
  Result<CollectionResult> placed = coabstract(data, placements, options);
  ASSERT_TRUE(placed.ok()) << placed.error().message;
  ASSERT_EQ(placed->scene.instances.size(), 4u);
  EXPECT_EQ(placed->scene.instances[0].spectrum, 0u);
  EXPECT_EQ(placed->scene.instances[1].spectrum, 0u);
  EXPECT_EQ(placed->scene.instances[0].translation, a.translation);
  EXPECT_EQ(placed->scene.instances[1].scale, 2.0);
  EXPECT_EQ(placed->scene.instances[1].translation, b.translation);
  const std::vector<implicit::Spectrum> rest = {data[1].spectrum, data[2].spectrum};
  const std::vector<Placement> grid = gridPlacement(rest);
  for (int k = 0; k < 2; ++k) {
    const implicit::SceneInstance& in = placed->scene.instances[2 + k];
    EXPECT_EQ(in.spectrum, static_cast<std::uint32_t>(1 + k));
    EXPECT_EQ(in.level, placed->chosen[1 + k]);
    // The scene stores float32 (quantizeToFloat32).
    EXPECT_NEAR(in.translation.x, grid[k].translation.x, 1e-6);
    EXPECT_NEAR(in.scale, grid[k].scale, 1e-6 * grid[k].scale);
  }
  EXPECT_TRUE(placed->scene.views.empty());  // no views given, none in the scene

  // Views become the scene's named cameras, in order, rounded to float32 like the instances; a
  // view the scene rejects (here a second "side") is an invalid argument.
  implicit::SceneView side, top;
  side.name = "side";
  side.eye = {0.1, 1.0, 6.0};
  top.name = "top";
  top.eye = {0.0, 8.0, 0.0};
  top.up = {0.0, 0.0, -1.0};
  top.fov_y_degrees = 30.0;
  const std::vector<implicit::SceneView> views = {side, top};
  Result<CollectionResult> viewed = coabstract(data, placements, options, views);
  ASSERT_TRUE(viewed.ok()) << viewed.error().message;
  ASSERT_EQ(viewed->scene.views.size(), 2u);
  EXPECT_EQ(viewed->scene.views[0].name, "side");
  EXPECT_EQ(viewed->scene.views[0].eye.x, static_cast<double>(0.1f));
  EXPECT_EQ(viewed->scene.views[1].up, glm::dvec3(0.0, 0.0, -1.0));
  EXPECT_EQ(viewed->scene.views[1].fov_y_degrees, 30.0);
  EXPECT_EQ(viewed->chosen, placed->chosen);  // views do not change the co-abstraction
  EXPECT_EQ(viewed->metrics.bytes_scene, sceneBytes(*viewed).size());
  const std::vector<implicit::SceneView> twice = {side, side};
  Result<CollectionResult> bad = coabstract(data, placements, options, twice);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("used twice"), std::string::npos) << bad.error().message;
  std::filesystem::remove_all(dir);
}

void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(Collection, PlacementFilesAreReadStrictly) {
  const std::filesystem::path dir = freshDir("coab_collection_placement");
  const std::filesystem::path good = dir / "scene.json";
  writeText(good, R"({"format": "coab-placement", "version": 1, "models": [
      {"file": "a.obj", "instances": [{"translation": [1, 2, 3]},
         {"translation": [0, 0, 0], "scale": 2, "rotation": {"axis": [0, 2, 0], "degrees": 90}}]},
      {"file": "/abs/b.obj", "instances": [{"translation": [0, 0, 0]}]}]})");
  Result<std::vector<CollectionInput>> p = readPlacement(good);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->size(), 2u);
  EXPECT_EQ((*p)[0].file, dir / "a.obj");  // relative to the placement file's folder
  EXPECT_EQ((*p)[1].file, std::filesystem::path("/abs/b.obj"));
  ASSERT_EQ((*p)[0].instances.size(), 2u);
  EXPECT_EQ((*p)[0].instances[0].translation, glm::dvec3(1, 2, 3));
  EXPECT_EQ((*p)[0].instances[0].scale, 1.0);
  // 90 degrees about +y takes +x to -z (right-handed): the first column is (0, 0, -1).
  const glm::dmat3& r = (*p)[0].instances[1].rotation;
  EXPECT_NEAR(r[0].x, 0.0, 1e-12);
  EXPECT_NEAR(r[0].z, -1.0, 1e-12);
  EXPECT_NEAR(r[2].x, 1.0, 1e-12);
  EXPECT_EQ((*p)[0].instances[1].scale, 2.0);

  const std::string head = R"({"format": "coab-placement", "version": 1, "models": [)";
  const struct {
    const char* body;
    const char* expect;  // in the message
  } bad[] = {
      {R"({"file": "a.obj", "instances": [{"translation": [1, 2]}]}]})", "3 numbers"},
      {R"({"file": "a.obj", "instances": [{"translation": [0, 0, 0], "scale": 0}]}]})", "scale"},
      {R"({"file": "a.obj", "instances": [{"translation": [0, 0, 0], "rotation": {"axis": [0, 0, 0], "degrees": 1}}]}]})",
       "axis"},
      {R"({"file": "a.obj", "instances": [{"translation": [0, 0, 0], "colour": 1}]}]})",
       "unknown member"},
      {R"({"file": "a.obj", "file": "b.obj", "instances": [{"translation": [0, 0, 0]}]}]})",
       "duplicate"},
      {R"({"file": "a.obj", "instances": []}]})", "non-empty"},
      {R"({"file": "a.obj", "instances": [{"translation": [0, 0, 1e400]}]}]})",
       ""},  // overflow or infinity
      {R"({"file": "a.obj"}]})", "missing member"},
  };
  for (const auto& b : bad) {
    const std::filesystem::path path = dir / "bad.json";
    writeText(path, head + b.body);
    Result<std::vector<CollectionInput>> r2 = readPlacement(path);
    ASSERT_FALSE(r2.ok()) << b.body;
    EXPECT_NE(r2.error().message.find(path.string()), std::string::npos) << r2.error().message;
    EXPECT_NE(r2.error().message.find(b.expect), std::string::npos) << r2.error().message;
  }
  // "data:" names resolve against the data folder, and need one.
  writeText(dir / "data.json",
            head + R"({"file": "data:chairs/c.obj", "instances": [{"translation": [0, 0, 0]}]}]})");
  Result<std::vector<CollectionInput>> data = readPlacement(dir / "data.json", "/data/dir");
  ASSERT_TRUE(data.ok()) << data.error().message;
  EXPECT_EQ((*data)[0].file, std::filesystem::path("/data/dir/chairs/c.obj"));
  EXPECT_FALSE(readPlacement(dir / "data.json").ok());
  // No "views": none.
  Result<PlacementFile> no_views = readPlacementFile(good);
  ASSERT_TRUE(no_views.ok()) << no_views.error().message;
  EXPECT_TRUE(no_views->views.empty());
  EXPECT_EQ(no_views->models.size(), 2u);
  writeText(dir / "bad.json", R"({"format": "other", "version": 1, "models": []})");
  EXPECT_FALSE(readPlacement(dir / "bad.json").ok());
  EXPECT_FALSE(readPlacement(dir / "missing.json").ok());
  std::filesystem::remove_all(dir);
}

TEST(Collection, PlacementViewsAreReadStrictly) {
  const std::filesystem::path dir = freshDir("coab_collection_views");
  const std::string head = R"({"format": "coab-placement", "version": 1, "models": [
      {"file": "a.obj", "instances": [{"translation": [0, 0, 0]}]}], "views": [)";
  const std::filesystem::path good = dir / "views.json";
  writeText(good, head + R"({"name": "street", "eye": [0, 1.7, 30], "target": [0, 2, -30]},
      {"name": "aerial", "eye": [0, 80, 0], "target": [0, 0, 0], "up": [0, 0, -1],
       "fov_y_degrees": 50}]})");
  Result<PlacementFile> p = readPlacementFile(good);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->models.size(), 1u);
  ASSERT_EQ(p->views.size(), 2u);
  EXPECT_EQ(p->views[0].name, "street");
  EXPECT_EQ(p->views[0].eye, glm::dvec3(0.0, 1.7, 30.0));
  EXPECT_EQ(p->views[0].target, glm::dvec3(0.0, 2.0, -30.0));
  EXPECT_EQ(p->views[0].up, glm::dvec3(0.0, 1.0, 0.0));  // the defaults
  EXPECT_EQ(p->views[0].fov_y_degrees, 40.0);
  EXPECT_EQ(p->views[1].up, glm::dvec3(0.0, 0.0, -1.0));
  EXPECT_EQ(p->views[1].fov_y_degrees, 50.0);
  // readPlacement gives the same models and drops the views.
  Result<std::vector<CollectionInput>> models = readPlacement(good);
  ASSERT_TRUE(models.ok());
  EXPECT_EQ((*models)[0].file, p->models[0].file);

  const struct {
    const char* views;
    const char* expect;  // in the message: the member, and the rule
  } bad[] = {
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 1]}]})", "placement.views[0].target"},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0], "fov_y_degrees": 0}]})",
       "placement.views[0].fov_y_degrees"},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0], "fov_y_degrees": 170}]})",
       "placement.views[0].fov_y_degrees"},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0], "fov_y_degrees": "wide"}]})",
       "placement.views[0].fov_y_degrees: expected a number"},
      {R"({"name": "a", "eye": [0, 5, 0], "target": [0, 0, 0]}]})", "placement.views[0].up"},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0], "up": [0, 0, 0]}]})",
       "placement.views[0].up"},
      {R"({"name": "a", "eye": [0, 0], "target": [0, 0, 0]}]})", "placement.views[0].eye"},
      {R"({"name": "a", "eye": [0, 0, 1e10], "target": [0, 0, 0]}]})", "placement.views[0].eye"},
      {R"({"name": "a", "eye": [0, 0, 1e400], "target": [0, 0, 0]}]})",
       "1e400"},  // the parser refuses the overflow
      {R"({"name": "", "eye": [0, 0, 1], "target": [0, 0, 0]}]})", "placement.views[0].name"},
      {R"({"name": 7, "eye": [0, 0, 1], "target": [0, 0, 0]}]})", "placement.views[0].name"},
      {R"({"name": "a", "target": [0, 0, 0]}]})", "missing member \"eye\""},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0], "zoom": 2}]})", "unknown member"},
      {R"({"name": "a", "name": "b", "eye": [0, 0, 1], "target": [0, 0, 0]}]})", "duplicate"},
      {R"({"name": "a", "eye": [0, 0, 1], "target": [0, 0, 0]},
          {"name": "a", "eye": [0, 0, 2], "target": [0, 0, 0]}]})",
       "placement.views[1].name"},
      {R"(7]})", "placement.views[0]"},
  };
  for (const auto& b : bad) {
    const std::filesystem::path path = dir / "bad.json";
    writeText(path, head + b.views);
    Result<PlacementFile> r = readPlacementFile(path);
    ASSERT_FALSE(r.ok()) << b.views;
    EXPECT_NE(r.error().message.find(path.string()), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(b.expect), std::string::npos) << r.error().message;
    EXPECT_FALSE(readPlacement(path).ok());
  }
  writeText(dir / "bad.json",
            R"({"format": "coab-placement", "version": 1, "models": [
      {"file": "a.obj", "instances": [{"translation": [0, 0, 0]}]}], "views": {}})");
  Result<PlacementFile> object = readPlacementFile(dir / "bad.json");
  ASSERT_FALSE(object.ok());
  EXPECT_NE(object.error().message.find("placement.views"), std::string::npos);
  std::filesystem::remove_all(dir);
}

AdHistogram spike(int bin) {
  AdHistogram h;
  h.bins.assign(kAdBins, 0.0f);
  h.bins[static_cast<std::size_t>(bin)] = 1.0f;
  return h;
}

TEST(Collection, IdentityAccuracyAndConsistency) {
  // Abstractions equal to their originals are matched to them (distance 0 < any other).
  const std::vector<AdHistogram> originals = {spike(0), spike(100), spike(2000)};
  EXPECT_EQ(identityAccuracy(originals, originals), 1.0);
  // Model 0's abstraction looks like original 1, model 1's like original 0: two misses of three.
  const std::vector<AdHistogram> swapped = {spike(100), spike(0), spike(2000)};
  EXPECT_NEAR(identityAccuracy(swapped, originals), 1.0 / 3.0, 1e-15);
  EXPECT_EQ(nearestOriginals(swapped, originals), (std::vector<int>{1, 0, 2}));
  // A spike in bin 4095 (distance row 127) is at D = 1 + 1 = 2 from each original (their spikes
  // lie in rows 0, 3 and 62): equidistant abstractions go to the lowest index, so only model 0
  // is matched.
  const std::vector<AdHistogram> flat(3, spike(4095));
  EXPECT_NEAR(identityAccuracy(flat, originals), 1.0 / 3.0, 1e-15);

  // Population standard deviation of {1, 3}: mean 2, deviations 1: sqrt(1) = 1.
  const double values[] = {1.0, 3.0};
  EXPECT_DOUBLE_EQ(standardDeviation(values), 1.0);
  const double one[] = {5.0};
  EXPECT_EQ(standardDeviation(one), 0.0);
}

}  // namespace
}  // namespace coab::coabstraction
