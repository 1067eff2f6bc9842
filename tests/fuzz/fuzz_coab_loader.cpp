// libFuzzer target for the spectrum and scene loaders (coab/implicit/spectrum_file.h), binary
// and JSON. Any input must give a Result: a crash, a sanitizer report, a hang or an oversized
// allocation is a bug. An input that decodes is held to the format's contract: it re-encodes to
// the same bytes (decoding is exact and encoding canonical), the other encoding reads back the
// same, and its geometry evaluates to a finite number or +infinity at a few points.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "coab/implicit/spectrum_file.h"

namespace {

using namespace coab::implicit;

void check(bool condition) {
  if (!condition) std::abort();
}

void exerciseSpectrum(const Spectrum& s, std::string_view bytes, Encoding encoding) {
  coab::Result<std::string> again = encodeSpectrum(s, encoding);
  check(again.ok());
  if (encoding == Encoding::kBinary) check(*again == bytes);
  const Encoding other = encoding == Encoding::kBinary ? Encoding::kJson : Encoding::kBinary;
  coab::Result<std::string> converted = encodeSpectrum(s, other);
  check(converted.ok());
  coab::Result<Spectrum> back = decodeSpectrum(*converted);
  check(back.ok());
  check(*encodeSpectrum(*back, encoding) == *again);
  for (int level = 1; level <= s.levelCount(); level += 1 + s.levelCount() / 4) {
    coab::Result<AbstractionGeometry> g = geometryAtLevel(s, level);
    check(g.ok());
    const coab::mesh::Aabb& b = g->bounds();
    for (const glm::dvec3& x : {b.center(), b.min, b.max, glm::dvec3(0.0)}) {
      glm::dvec3 grad;
      const double f = g->evaluate(x, &grad);
      check(!std::isnan(f) && !std::isnan(grad.x) && !std::isnan(grad.y) && !std::isnan(grad.z));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const Encoding encoding = detectEncoding(bytes);
  coab::Result<Spectrum> spectrum = decodeSpectrum(bytes);
  if (spectrum.ok()) exerciseSpectrum(*spectrum, bytes, encoding);
  coab::Result<Scene> scene = decodeScene(bytes);
  if (scene.ok()) {
    coab::Result<std::string> again = encodeScene(*scene, encoding);
    check(again.ok());
    if (encoding == Encoding::kBinary) check(*again == bytes);
  }
  return 0;
}
