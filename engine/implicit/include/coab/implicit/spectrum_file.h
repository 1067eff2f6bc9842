// Spectrum (.coab) and scene (.coabscene) files, binary and JSON. The layouts are documented
// field by field in docs/FORMAT.md.
//
// Binary: magic "COAB", a 16-bit version (kFormatVersion) and kind, little endian throughout,
// every real number float32, every count explicit and checked against the bytes left before
// anything is allocated from it. The JSON form holds the same content (numbers are written as the
// shortest decimal that reads back as the same float32), so conversion both ways is exact:
// binary -> JSON -> binary and JSON -> binary -> JSON give the same bytes, for files the engine
// wrote. Encoding is deterministic: the same content gives the same bytes.
//
// Nothing in a file is trusted. Decoding checks every field (magic, version, kind, the size field
// against the real size, counts against the bytes left, enums, degrees, reserved bytes and
// padding zero, finite numbers, ranges, frames orthonormal within kFrameTolerance) and then the
// whole content (validateSpectrum / validateScene). Errors are kParseError (malformed),
// kUnsupported (a newer version), kLimitExceeded (a count or size over the bounds), with a message
// that says where: "byte 120: level 1, element 0: face 2 (+y): degree 7 (must be 1..4)" for
// binary files, "spectrum.levels[0].elements[0].faces[2].degree: 7 (must be 1..4)" for JSON.
//
// Writing goes through coab::writeFileAtomic (a temporary name, then rename).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"

namespace coab::implicit {

inline constexpr std::uint16_t kFormatVersion = 1;
// Scenes with views are version 2 (the view section after the instances); scenes without views,
// and every spectrum, stay version 1, so that their bytes are those an older writer gave.
inline constexpr std::uint16_t kSceneViewsVersion = 2;
inline constexpr std::uint16_t kKindSpectrum = 1;
inline constexpr std::uint16_t kKindScene = 2;
// Bound on any spectrum or scene file read (binary or JSON).
inline constexpr std::uint64_t kMaxImplicitFileBytes = std::uint64_t{256} << 20;
// Bound on JSON nesting (the schemas nest 6 deep).
inline constexpr int kMaxImplicitJsonDepth = 32;

enum class Encoding { kBinary, kJson };

// Binary when the bytes start with the magic "COAB", JSON otherwise.
Encoding detectEncoding(std::string_view bytes);

// Encodes a copy rounded to float32 (quantizeToFloat32) after validating it.
// Errors: kInvalidArgument (the content fails validateSpectrum after rounding).
Result<std::string> encodeSpectrum(const Spectrum& spectrum, Encoding encoding);
// Decodes either encoding (detectEncoding). Errors as described above.
Result<Spectrum> decodeSpectrum(std::string_view bytes);
Result<Spectrum> decodeSpectrumBinary(std::string_view bytes);
Result<Spectrum> decodeSpectrumJson(std::string_view text);

Result<std::string> encodeScene(const Scene& scene, Encoding encoding);
Result<Scene> decodeScene(std::string_view bytes);
Result<Scene> decodeSceneBinary(std::string_view bytes);
Result<Scene> decodeSceneJson(std::string_view text);

// The kind of a file's content: kKindSpectrum, kKindScene, or 0 when it is neither (read from the
// binary header, or from the JSON "format" member).
std::uint16_t detectKind(std::string_view bytes);

// File helpers: errors are prefixed with the path. Reading is bounded by kMaxImplicitFileBytes.
// The extension picks the decoder: .coab / .coabscene binary, .json JSON, anything else by
// content (detectEncoding), so that a .coab file without the magic is reported as such.
Result<Spectrum> readSpectrum(const std::filesystem::path& path);
Status writeSpectrum(const std::filesystem::path& path, const Spectrum& spectrum,
                     Encoding encoding);
Result<Scene> readScene(const std::filesystem::path& path);
Status writeScene(const std::filesystem::path& path, const Scene& scene, Encoding encoding);

}  // namespace coab::implicit
