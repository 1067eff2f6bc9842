// The spectrum cache: content keys (XXH3-128, Y. Collet, xxHash 0.8) and the checked entry
// format described in spectrum_cache.h.
#include "coab/coabstraction/spectrum_cache.h"

#include <cmath>
#include <cstdio>
#include <system_error>

#include <xxhash.h>

#include "coab/core/byte_io.h"
#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"

namespace coab::coabstraction {

namespace {

constexpr char kMagic[8] = {'C', 'O', 'A', 'B', 'C', 'A', 'C', 'H'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 16 + 8 + 8;
// Bound on one entry: a spectrum file's bound plus the histograms of kMaxLevels levels.
constexpr std::uint64_t kMaxEntryBytes =
    implicit::kMaxImplicitFileBytes + (implicit::kMaxLevels + 1) * (kAdBins * 4 + 64);

ContentHash fromXxh(XXH128_hash_t h) {
  XXH128_canonical_t canonical;
  XXH128_canonicalFromHash(&canonical, h);
  ContentHash out{};
  for (int i = 0; i < 16; ++i)
    out[i] = canonical.digest[i];
  return out;
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool finiteHistogram(const AdHistogram& h) {
  if (h.bins.size() != static_cast<std::size_t>(kAdBins)) return false;
  for (float v : h.bins) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

void writeHistogram(ByteWriter& w, const AdHistogram& h) {
  for (float v : h.bins)
    w.f32(v);
}

Result<AdHistogram> readHistogram(ByteCursor& c) {
  COAB_TRY(c.need(static_cast<std::size_t>(kAdBins) * 4, "histogram"));
  AdHistogram h;
  h.bins.resize(kAdBins);
  for (float& v : h.bins) {
    Result<double> x = c.f32("histogram bin");
    if (!x.ok()) return x.error();
    v = static_cast<float>(*x);
  }
  return h;
}

}  // namespace

ContentHash contentHash(std::string_view bytes) {
  return fromXxh(XXH3_128bits(bytes.data(), bytes.size()));
}

std::string hexDigest(const ContentHash& hash) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : hash) {
    out.push_back(kHex[b >> 4]);
    out.push_back(kHex[b & 15]);
  }
  return out;
}

std::string spectrumOptionsKey(const abstraction::SpectrumOptions& o) {
  std::string k;
  auto add = [&k](const char* name, const std::string& value) {
    k += name;
    k += '=';
    k += value;
    k += ';';
  };
  add("seed", std::to_string(o.seed));
  add("gamma", fmt(o.gamma));
  add("grid", std::to_string(o.grid));
  add("points", std::to_string(static_cast<int>(o.points)));
  add("surface_points", std::to_string(o.surface_points));
  add("pool", std::to_string(o.pool.pool_size));
  for (double share : o.pool.shares)
    add("share", fmt(share));
  add("min_extent", fmt(o.pool.min_extent));
  add("max_extent", fmt(o.pool.max_extent));
  add("locality_radius", fmt(o.pool.locality_radius));
  add("locality_retries", std::to_string(o.pool.locality_retries));
  add("radius_tolerance", fmt(o.pool.radius_tolerance));
  add("attempts", std::to_string(o.pool.attempts_per_candidate));
  add("area_exponent", fmt(o.scoring.area_exponent));
  add("coverage_samples", std::to_string(o.scoring.coverage_samples));
  add("trials", std::to_string(o.beautify.trials));
  add("max_degree", std::to_string(o.beautify.max_degree));
  add("min_improvement", fmt(o.beautify.min_improvement));
  add("min_points", std::to_string(o.beautify.min_points));
  add("max_lipschitz", fmt(o.beautify.max_lipschitz));
  add("merge_tolerance", fmt(o.beautify.merge_tolerance));
  add("merge_angle", fmt(o.beautify.merge_max_angle_degrees));
  add("beautify", o.beautify_faces ? "1" : "0");
  add("merge", o.merge ? "1" : "0");
  add("blend", o.blend.enabled ? "1" : "0");
  for (double c : o.blend.ladder)
    add("blend_ladder", fmt(c));
  add("blend_improvement", fmt(o.blend.min_improvement));
  add("blend_points", std::to_string(o.blend.min_junction_points));
  add("guards", o.guards ? "1" : "0");
  add("symmetry", o.symmetry ? "1" : "0");
  add("guard_tries", std::to_string(o.max_guard_tries));
  add("visited", fmt(o.visited_fraction));
  add("level_one_max", std::to_string(o.max_level_one_subvolumes));
  add("matched_stop", fmt(o.matched_fraction_stop));
  add("matched_stop_min_level", std::to_string(o.matched_stop_min_level));
  add("match_radius", fmt(o.match_radius));
  add("max_fidelity_loss", fmt(o.max_fidelity_loss));
  add("min_relative_score", fmt(o.min_relative_score));
  add("min_volume", fmt(o.min_volume));
  add("max_levels", std::to_string(o.max_levels));
  add("hidden", fmt(o.hidden_fraction));
  add("new_shell", fmt(o.min_new_shell_matched));
  add("cycle_undo", fmt(o.cycle_undo_fraction));
  add("fidelity_samples", std::to_string(o.fidelity_samples));
  add("fidelity_resolution", std::to_string(o.fidelity_resolution));
  add("backend", o.backend == abstraction::Backend::kGpu ? "gpu" : "cpu");
  return k;
}

ContentHash cacheKey(std::string_view mesh_bytes, const abstraction::SpectrumOptions& spectrum,
                     const AdOptions& histograms) {
  const ContentHash mesh = contentHash(mesh_bytes);
  std::string text = "coabstract-spectrum-cache;version=" + std::to_string(kCacheVersion) + ";";
  text += "mesh=" + hexDigest(mesh) + ";";
  text += spectrumOptionsKey(spectrum);
  text += "ad_method=" + std::to_string(kAdMethodVersion) + ";";
  text += "ad_samples=" + std::to_string(histograms.samples) + ";";
  text += "ad_resolution=" + std::to_string(histograms.resolution) + ";";
  text += "ad_seed=" + std::to_string(histograms.seed) + ";";
  return contentHash(text);
}

Result<std::string> encodeCacheEntry(const ContentHash& key, const ModelData& data) {
  if (data.levels.size() != static_cast<std::size_t>(data.spectrum.levelCount())) {
    return makeError(ErrorCode::kInvalidArgument,
                     "cache entry: " + std::to_string(data.levels.size()) + " level reports for " +
                         std::to_string(data.spectrum.levelCount()) + " levels");
  }
  if (!finiteHistogram(data.original)) {
    return makeError(ErrorCode::kInvalidArgument, "cache entry: the original's histogram");
  }
  Result<std::string> spectrum =
      implicit::encodeSpectrum(data.spectrum, implicit::Encoding::kBinary);
  if (!spectrum.ok()) return spectrum.error();

  ByteWriter payload;
  payload.u32(static_cast<std::uint32_t>(data.levels.size()));
  payload.u32(static_cast<std::uint32_t>(kAdBins));
  payload.u64(data.source_bytes);
  for (std::size_t i = 0; i < data.levels.size(); ++i) {
    const CachedLevel& l = data.levels[i];
    if (!std::isfinite(l.entropy) || !std::isfinite(l.volume) || !std::isfinite(l.chamfer) ||
        !std::isfinite(l.hausdorff95) || !finiteHistogram(l.histogram)) {
      return makeError(ErrorCode::kInvalidArgument, "cache entry: level " + std::to_string(i + 1) +
                                                        " has a non-finite value "
                                                        "or a histogram of the wrong size");
    }
    payload.f64(l.entropy);
    payload.f64(l.volume);
    payload.f64(l.chamfer);
    payload.f64(l.hausdorff95);
    writeHistogram(payload, l.histogram);
  }
  writeHistogram(payload, data.original);
  payload.u32(static_cast<std::uint32_t>(spectrum->size()));
  payload.bytes(*spectrum);
  const std::string body = payload.take();

  ByteWriter w;
  w.bytes(std::string_view(kMagic, 8));
  w.u32(kCacheVersion);
  w.u32(0);
  w.bytes(std::string_view(reinterpret_cast<const char*>(key.data()), key.size()));
  w.u64(body.size());
  w.u64(XXH3_64bits(body.data(), body.size()));
  w.bytes(body);
  return w.take();
}

Result<ModelData> decodeCacheEntry(std::string_view bytes, const ContentHash& key) {
  auto parse = [](std::size_t at, const std::string& message) {
    return errorAtByte(at, ErrorCode::kParseError, message);
  };
  ByteCursor c(bytes);
  Result<std::string_view> magic = c.take(8, "the magic");
  if (!magic.ok()) return magic.error();
  if (*magic != std::string_view(kMagic, 8)) return parse(0, "not a spectrum cache entry");
  Result<std::uint32_t> version = c.u32("the version");
  if (!version.ok()) return version.error();
  if (*version != kCacheVersion) {
    return makeError(ErrorCode::kUnsupported, "cache entry version " + std::to_string(*version) +
                                                  " (this engine reads " +
                                                  std::to_string(kCacheVersion) + ")");
  }
  Result<std::uint32_t> reserved = c.u32("the header");
  if (!reserved.ok()) return reserved.error();
  if (*reserved != 0) return parse(12, "reserved header bytes are not zero");
  Result<std::string_view> stored_key = c.take(16, "the key");
  if (!stored_key.ok()) return stored_key.error();
  if (*stored_key != std::string_view(reinterpret_cast<const char*>(key.data()), key.size())) {
    return parse(16, "the entry's key is not the one asked for");
  }
  Result<std::uint64_t> size = c.u64("the payload size");
  if (!size.ok()) return size.error();
  Result<std::uint64_t> checksum = c.u64("the checksum");
  if (!checksum.ok()) return checksum.error();
  if (*size != c.left()) {
    return parse(32, "payload size " + std::to_string(*size) + " but " + std::to_string(c.left()) +
                         " bytes follow");
  }
  const std::string_view body = c.rest();
  if (XXH3_64bits(body.data(), body.size()) != *checksum) {
    return parse(40, "checksum mismatch (the entry is corrupted)");
  }

  ByteCursor p(body, kHeaderBytes);
  ModelData data;
  Result<std::uint32_t> levels = p.u32("the level count");
  if (!levels.ok()) return levels.error();
  Result<std::uint32_t> bins = p.u32("the histogram size");
  if (!bins.ok()) return bins.error();
  if (*bins != static_cast<std::uint32_t>(kAdBins)) {
    return parse(p.offset() - 4, "histograms of " + std::to_string(*bins) + " bins (expected " +
                                     std::to_string(kAdBins) + ")");
  }
  const std::size_t per_level = 4 * 8 + static_cast<std::size_t>(kAdBins) * 4;
  if (*levels < 1 || *levels > implicit::kMaxLevels || *levels > p.left() / per_level) {
    return parse(p.offset() - 8,
                 "level count " + std::to_string(*levels) + " is out of range for the bytes left");
  }
  Result<std::uint64_t> source_bytes = p.u64("the source size");
  if (!source_bytes.ok()) return source_bytes.error();
  data.source_bytes = *source_bytes;
  data.levels.resize(*levels);
  for (CachedLevel& l : data.levels) {
    double* fields[4] = {&l.entropy, &l.volume, &l.chamfer, &l.hausdorff95};
    for (double* f : fields) {
      Result<double> v = p.f64("a level value");
      if (!v.ok()) return v.error();
      *f = *v;
    }
    Result<AdHistogram> h = readHistogram(p);
    if (!h.ok()) return h.error();
    l.histogram = std::move(*h);
  }
  Result<AdHistogram> original = readHistogram(p);
  if (!original.ok()) return original.error();
  data.original = std::move(*original);
  Result<std::uint32_t> spectrum_size = p.u32("the spectrum size");
  if (!spectrum_size.ok()) return spectrum_size.error();
  if (*spectrum_size != p.left()) {
    return parse(p.offset() - 4, "spectrum size " + std::to_string(*spectrum_size) + " but " +
                                     std::to_string(p.left()) + " bytes follow");
  }
  Result<implicit::Spectrum> spectrum = implicit::decodeSpectrumBinary(p.rest());
  if (!spectrum.ok()) {
    return parse(p.offset(), "the spectrum: " + spectrum.error().message);
  }
  if (spectrum->levelCount() != static_cast<int>(*levels)) {
    return parse(p.offset(), "the spectrum has " + std::to_string(spectrum->levelCount()) +
                                 " levels, the entry " + std::to_string(*levels));
  }
  data.spectrum = std::move(*spectrum);
  return data;
}

std::filesystem::path SpectrumCache::entryPath(const ContentHash& key) const {
  return dir_ / (hexDigest(key) + ".coabcache");
}

Result<std::optional<ModelData>> SpectrumCache::load(const ContentHash& key) const {
  const std::filesystem::path path = entryPath(key);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::optional<ModelData>();
  Result<std::string> bytes = readFile(path, kMaxEntryBytes);
  if (!bytes.ok()) return bytes.error();
  Result<ModelData> data = decodeCacheEntry(*bytes, key);
  if (!data.ok()) {
    return makeError(data.error().code, path.string() + ": " + data.error().message);
  }
  return std::optional<ModelData>(std::move(*data));
}

Status SpectrumCache::store(const ContentHash& key, const ModelData& data) const {
  Result<std::string> bytes = encodeCacheEntry(key, data);
  if (!bytes.ok()) return bytes.error();
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) {
    return makeError(ErrorCode::kIoError,
                     dir_.string() + ": cannot create the cache folder (" + ec.message() + ")");
  }
  return writeFileAtomic(entryPath(key), *bytes);
}

}  // namespace coab::coabstraction
