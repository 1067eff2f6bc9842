// Typed results: every fallible engine function returns Result<T> (or Status) instead of throwing
// across the API or terminating the process. The engine never calls exit(); the host program maps
// an Error's code to its exit status.
#pragma once

#include <cassert>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace coab {

// What went wrong, coarsely, so callers can react (the CLI exits 1 for bad input, and the GPU
// layer's "unavailable" makes callers fall back to CPU paths).
enum class ErrorCode {
  kInvalidArgument,  // a caller passed something out of contract (options, sizes)
  kIoError,          // the file system said no: missing file, unreadable, cannot write
  kParseError,       // a file's content is malformed or violates the format
  kUnsupported,      // well-formed but uses a feature the engine does not implement
  kLimitExceeded,    // a size or count over the engine's bounds (file size, nesting, counts)
  kEmpty,            // well-formed but holds nothing usable (no triangles left)
  kGpuUnavailable,   // no Vulkan loader, no device, or no device that can run the kernels
  kGpuError,         // a Vulkan call failed on a device that exists
  kInternal,         // a broken invariant inside the engine: a bug
};

const char* errorCodeName(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;  // one line for a person; names the file or object and the problem

  // Returns a copy whose message is "<context>: <message>".
  Error withContext(const std::string& context) const { return {code, context + ": " + message}; }
};

// Result<T>: a T or an Error. Access value() only after checking ok().
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : storage_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : storage_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(storage_); }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<T>(storage_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<T>(storage_);
  }
  T&& value() && {
    assert(ok());
    return std::get<T>(std::move(storage_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    assert(!ok());
    return std::get<Error>(storage_);
  }

 private:
  std::variant<T, Error> storage_;
};

// Status: success or an Error, for functions with no value to return.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design
  static Status Ok() { return {}; }

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

inline Error makeError(ErrorCode code, std::string message) {
  return {code, std::move(message)};
}

}  // namespace coab

// Propagates a failed Result/Status from the current function. Usage: COAB_TRY(status_expr);
#define COAB_TRY(expr)                                           \
  do {                                                           \
    auto&& coab_try_result_ = (expr);                            \
    if (!coab_try_result_.ok()) return coab_try_result_.error(); \
  } while (false)
