// The spectrum cache: content keys and the checked entry format (spectrum_cache.h).
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "coab/coabstraction/spectrum_cache.h"
#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"

namespace coab::coabstraction {
namespace {

// A two-level spectrum of boxes (level 1 a box, level 2 a smaller box added on top) with made-up
// level data: the cache stores whatever it is given, so the values only need to be recognisable.
ModelData sampleData() {
  ModelData d;
  implicit::Spectrum& s = d.spectrum;
  s.source = "sample.obj";
  s.transform.scale = 2.0;
  s.transform.offset = {1.0, 2.0, 3.0};
  s.bbox.min = glm::dvec3(-0.4);
  s.bbox.max = glm::dvec3(0.4);
  for (int level = 0; level < 2; ++level) {
    implicit::Frame f;
    f.origin = glm::dvec3(0.0, 0.2 * level, 0.0);
    implicit::Element e;
    e.subvolume = implicit::Subvolume::fromPrimitive(
        implicit::Primitive::box(f, {0.3 - 0.1 * level, 0.2, 0.25}));
    s.levels.push_back({{e}});
  }
  implicit::quantizeToFloat32(s);
  for (int level = 0; level < 2; ++level) {
    CachedLevel l;
    l.entropy = 1.5 + level;
    l.volume = 0.25 / (level + 1);
    l.chamfer = 0.02 / (level + 1);
    l.hausdorff95 = 0.05 / (level + 1);
    l.histogram.bins.assign(kAdBins, 0.0f);
    l.histogram.bins[static_cast<std::size_t>(level * 37)] = 1.0f;
    d.levels.push_back(l);
  }
  d.original.bins.assign(kAdBins, 1.0f / kAdBins);
  d.source_bytes = 12345;
  return d;
}

TEST(SpectrumCache, HashesSeparateContentAndRepeat) {
  // XXH3-128 is deterministic and, for inputs that differ in one byte, collides with
  // probability 2^-128: equal inputs give equal digests, these different ones different digests.
  EXPECT_EQ(contentHash("abc"), contentHash("abc"));
  EXPECT_NE(contentHash("abc"), contentHash("abd"));
  EXPECT_NE(contentHash(""), contentHash(std::string(1, '\0')));
  const std::string hex = hexDigest(contentHash("abc"));
  ASSERT_EQ(hex.size(), 32u);
  EXPECT_EQ(hex.find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST(SpectrumCache, KeyDependsOnEveryResultOptionButNotThreads) {
  const std::string mesh = "v 0 0 0\n";
  abstraction::SpectrumOptions base;
  AdOptions ad;
  const ContentHash key = cacheKey(mesh, base, ad);
  abstraction::SpectrumOptions threads = base;
  threads.threads = 7;  // results do not depend on the thread count (spectrum_builder.h)
  EXPECT_EQ(cacheKey(mesh, threads, ad), key);
  AdOptions ad_threads = ad;
  ad_threads.threads = 3;
  EXPECT_EQ(cacheKey(mesh, base, ad_threads), key);

  EXPECT_NE(cacheKey(mesh + " ", base, ad), key);
  abstraction::SpectrumOptions o = base;
  o.seed = 2;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.pool.pool_size = 25000;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.scoring.area_exponent = 1.0;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.backend = abstraction::Backend::kGpu;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.guards = false;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.blend.enabled = false;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  o = base;
  o.blend.ladder[3] = 8.0;
  EXPECT_NE(cacheKey(mesh, o, ad), key);
  AdOptions other = ad;
  other.resolution = 64;
  EXPECT_NE(cacheKey(mesh, base, other), key);
}

TEST(SpectrumCache, EntryRoundTrips) {
  const ModelData d = sampleData();
  const ContentHash key = contentHash("key");
  Result<std::string> bytes = encodeCacheEntry(key, d);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message;
  Result<ModelData> back = decodeCacheEntry(*bytes, key);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->source_bytes, d.source_bytes);
  ASSERT_EQ(back->levels.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back->levels[i].entropy, d.levels[i].entropy);
    EXPECT_EQ(back->levels[i].volume, d.levels[i].volume);
    EXPECT_EQ(back->levels[i].chamfer, d.levels[i].chamfer);
    EXPECT_EQ(back->levels[i].hausdorff95, d.levels[i].hausdorff95);
    EXPECT_EQ(back->levels[i].histogram.bins, d.levels[i].histogram.bins);
  }
  EXPECT_EQ(back->original.bins, d.original.bins);
  // The spectrum is stored as its .coab bytes: it must encode to the same bytes again.
  EXPECT_EQ(*implicit::encodeSpectrum(back->spectrum, implicit::Encoding::kBinary),
            *implicit::encodeSpectrum(d.spectrum, implicit::Encoding::kBinary));
  // Encoding is deterministic.
  EXPECT_EQ(*encodeCacheEntry(key, *back), *bytes);
}

TEST(SpectrumCache, EveryCorruptionIsDetected) {
  const ContentHash key = contentHash("key");
  const std::string bytes = *encodeCacheEntry(key, sampleData());
  // Every byte is covered: the header fields are each checked (magic, version, reserved, key,
  // size, checksum) and the payload by its XXH3-64 checksum, which detects any change of one
  // byte with probability 1 - 2^-64.
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] = static_cast<char>(bad[i] ^ 0x20);
    EXPECT_FALSE(decodeCacheEntry(bad, key).ok()) << "byte " << i;
  }
  // Every truncation, and trailing garbage.
  for (std::size_t n = 0; n < bytes.size(); n += 7)
    EXPECT_FALSE(decodeCacheEntry(bytes.substr(0, n), key).ok()) << n << " bytes";
  EXPECT_FALSE(decodeCacheEntry(bytes + "x", key).ok());
  // Another key's entry (a hash collision of file names, or a renamed file) is refused.
  EXPECT_FALSE(decodeCacheEntry(bytes, contentHash("other")).ok());
}

TEST(SpectrumCache, RefusesInconsistentData) {
  ModelData d = sampleData();
  d.levels.pop_back();  // one level report for two levels
  EXPECT_EQ(encodeCacheEntry(contentHash("k"), d).error().code, ErrorCode::kInvalidArgument);
  d = sampleData();
  d.levels[1].histogram.bins.resize(10);
  EXPECT_EQ(encodeCacheEntry(contentHash("k"), d).error().code, ErrorCode::kInvalidArgument);
  d = sampleData();
  d.levels[0].entropy = std::numeric_limits<double>::infinity();
  EXPECT_EQ(encodeCacheEntry(contentHash("k"), d).error().code, ErrorCode::kInvalidArgument);
}

TEST(SpectrumCache, StoresLoadsAndReportsCorruptedFiles) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "coab_cache_test" / "nested";
  std::filesystem::remove_all(dir.parent_path());
  const SpectrumCache cache(dir);
  const ContentHash key = contentHash("entry");
  Result<std::optional<ModelData>> missing = cache.load(key);
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());

  ASSERT_TRUE(cache.store(key, sampleData()).ok());  // creates the folders
  Result<std::optional<ModelData>> hit = cache.load(key);
  ASSERT_TRUE(hit.ok()) << hit.error().message;
  ASSERT_TRUE(hit->has_value());
  EXPECT_EQ((*hit)->levels.size(), 2u);

  // Corrupt the file on disk: load reports it, naming the path.
  std::string bytes = *readFile(cache.entryPath(key));
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 1);
  ASSERT_TRUE(writeFileAtomic(cache.entryPath(key), bytes).ok());
  Result<std::optional<ModelData>> bad = cache.load(key);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kParseError);
  EXPECT_NE(bad.error().message.find(cache.entryPath(key).string()), std::string::npos);
  std::filesystem::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace coab::coabstraction
