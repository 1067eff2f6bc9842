// The spectrum cache (DESIGN.md section 6): everything the co-abstraction needs from one model,
// kept on disk by the mesh's content and the options that made it, so adding or removing a model
// re-runs only the optimization.
//
// An entry holds the spectrum (its .coab bytes), each level's report (individual entropy eq. 6,
// normalized volume, fidelity) and AD histogram, and the original mesh's AD histogram. Its key is
// the XXH3 128-bit hash of: a cache format tag, the XXH3-128 of the mesh file's bytes, and a
// canonical text of every option that changes the result (spectrumOptionsKey, AdOptions); the
// thread count is not part of it (results do not depend on it), the backend is (the GPU path
// agrees with the CPU's within the scorers' tolerance, not bit for bit).
//
// File: <dir>/<32 hex digits of the key>.coabcache, little endian:
//   "COABCACH" (8 bytes), u32 version (kCacheVersion), u32 0, key (16 bytes),
//   u64 payload bytes, u64 XXH3-64 of the payload, payload.
// Payload: u32 level count N, u32 histogram bins (kAdBins), u64 source bytes,
//   per level: f64 entropy, f64 volume, f64 chamfer, f64 hausdorff95, kAdBins f32 histogram;
//   the original's kAdBins f32 histogram; u32 length + the .coab bytes.
// A reader checks everything (magic, version, key, sizes, checksum, finite values, the spectrum
// through implicit::decodeSpectrum, its level count against N); any failure is reported as
// kParseError with the path, and the caller rebuilds the entry. Entries are written through
// writeFileAtomic, so a crash never leaves half an entry.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/coabstraction/ad_histogram.h"
#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"

namespace coab::coabstraction {

inline constexpr std::uint32_t kCacheVersion = 1;

using ContentHash = std::array<std::uint8_t, 16>;

// XXH3-128 of `bytes`, big-endian digest order (as xxhsum prints it).
ContentHash contentHash(std::string_view bytes);
std::string hexDigest(const ContentHash& hash);

// A canonical text of every SpectrumOptions field that changes the spectrum (not `threads`).
std::string spectrumOptionsKey(const abstraction::SpectrumOptions& options);

// The cache key of a mesh file's bytes under these options.
ContentHash cacheKey(std::string_view mesh_bytes, const abstraction::SpectrumOptions& spectrum,
                     const AdOptions& histograms);

// One level's data beside its geometry.
struct CachedLevel {
  double entropy = 0.0;   // H^n (eq. 6)
  double volume = 0.0;    // normalized volume added or removed
  double chamfer = -1.0;  // fidelity to the original; -1 when not measured
  double hausdorff95 = -1.0;
  AdHistogram histogram;
};

// What the co-abstraction needs from one model.
struct ModelData {
  implicit::Spectrum spectrum;
  std::vector<CachedLevel> levels;  // one per spectrum level
  AdHistogram original;             // the original mesh's histogram
  std::uint64_t source_bytes = 0;   // size of the mesh file
};

// Encodes an entry (ModelData with levels.size() == spectrum.levelCount() and histograms of
// kAdBins). Errors: kInvalidArgument (sizes that disagree, a non-finite value), those of
// implicit::encodeSpectrum.
Result<std::string> encodeCacheEntry(const ContentHash& key, const ModelData& data);
// Decodes and checks an entry for `key`. Errors: kParseError (anything wrong, with the byte
// offset), kUnsupported (another version).
Result<ModelData> decodeCacheEntry(std::string_view bytes, const ContentHash& key);

class SpectrumCache {
 public:
  // A cache in `dir` (created on first store).
  explicit SpectrumCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

  std::filesystem::path entryPath(const ContentHash& key) const;
  // std::nullopt when there is no entry; kParseError / kUnsupported / kIoError (the message
  // names the path) when the entry is unreadable or corrupted (the caller rebuilds and stores it
  // again).
  Result<std::optional<ModelData>> load(const ContentHash& key) const;
  // Errors: kIoError naming the path.
  Status store(const ContentHash& key, const ModelData& data) const;

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

}  // namespace coab::coabstraction
