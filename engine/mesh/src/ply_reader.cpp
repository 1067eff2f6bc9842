// Placeholder: replaced by the real reader.
#include "readers.h"

namespace coab::mesh::detail {
Result<RawMesh> readPly(std::string_view, const ReadContext&) {
  return makeError(ErrorCode::kUnsupported, "reader not implemented yet");
}
}  // namespace coab::mesh::detail
