#include "coab/core/result.h"

namespace coab {

const char* errorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kIoError:
      return "i/o error";
    case ErrorCode::kParseError:
      return "parse error";
    case ErrorCode::kUnsupported:
      return "unsupported";
    case ErrorCode::kLimitExceeded:
      return "limit exceeded";
    case ErrorCode::kEmpty:
      return "empty";
    case ErrorCode::kGpuUnavailable:
      return "gpu unavailable";
    case ErrorCode::kGpuError:
      return "gpu error";
    case ErrorCode::kInternal:
      return "internal error";
  }
  return "unknown";
}

}  // namespace coab
