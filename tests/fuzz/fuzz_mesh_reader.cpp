// libFuzzer target for one mesh reader (the format is fixed per target by COAB_FUZZ_FORMAT).
// Any input must give a Result (ok or error): a crash, a sanitizer report, a hang or an oversized
// allocation is a bug. External glTF files are refused (empty base folder), so the fuzzer only
// exercises parsing.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "coab/mesh/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using coab::Result;
  using namespace coab::mesh;
  LoadOptions options;
  options.max_file_bytes = 1 << 20;
  options.max_elements = 1 << 20;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  Result<RawMesh> raw = parseRawMesh(bytes, "fuzz-input", COAB_FUZZ_FORMAT, {}, options);
  if (raw.ok()) {
    Result<TriangleMesh> mesh = buildTriangleMesh(std::move(raw).value());
    (void)mesh.ok();
  }
  return 0;
}
