// Little-endian binary encoding for the engine's file formats (spectrum and scene files,
// implicit/spectrum_file.h; the spectrum cache, coabstraction/spectrum_cache.h).
//
// ByteWriter appends fixed-width little-endian integers and IEEE floats to a string.
// ByteCursor reads them back from untrusted bytes: every read first checks the bytes left and
// fails with kParseError ("byte N: file ends inside <what> (k bytes needed, m left)"), and the
// float reads reject non-finite values, so a decoder built on it never reads out of bounds and
// never lets a NaN or infinity through.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "coab/core/result.h"

namespace coab {

// An error of kind `code` located at byte `offset` of a file: "byte <offset>: <message>".
inline Error errorAtByte(std::size_t offset, ErrorCode code, const std::string& message) {
  return makeError(code, "byte " + std::to_string(offset) + ": " + message);
}

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { putLe(v, 2); }
  void u32(std::uint32_t v) { putLe(v, 4); }
  void u64(std::uint64_t v) { putLe(v, 8); }
  // The float32 nearest to v (callers pass values a float can hold).
  void f32(double v) { u32(std::bit_cast<std::uint32_t>(static_cast<float>(v))); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::string_view b) { out_.append(b); }
  void padTo4() {
    while (out_.size() % 4 != 0)
      u8(0);
  }
  // Overwrites 8 bytes at `at` (< size() - 7) with v.
  void patchU64(std::size_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i)
      out_[at + i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::size_t size() const { return out_.size(); }
  std::string take() { return std::move(out_); }

 private:
  void putLe(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i)
      u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::string out_;
};

class ByteCursor {
 public:
  // `base`: the offset of bytes[0] in the outermost file, for messages.
  explicit ByteCursor(std::string_view bytes, std::size_t base = 0) : bytes_(bytes), base_(base) {}

  std::size_t pos() const { return pos_; }
  std::size_t offset() const { return base_ + pos_; }
  std::size_t left() const { return bytes_.size() - pos_; }
  std::string_view rest() const { return bytes_.substr(pos_); }

  Status need(std::size_t n, const char* what) const {
    if (left() < n) {
      return errorAtByte(offset(), ErrorCode::kParseError,
                         std::string("file ends inside ") + what + " (" + std::to_string(n) +
                             " bytes needed, " + std::to_string(left()) + " left)");
    }
    return Status::Ok();
  }
  Result<std::uint8_t> u8(const char* what) {
    COAB_TRY(need(1, what));
    return static_cast<std::uint8_t>(bytes_[pos_++]);
  }
  Result<std::uint16_t> u16(const char* what) { return getLe<std::uint16_t>(2, what); }
  Result<std::uint32_t> u32(const char* what) { return getLe<std::uint32_t>(4, what); }
  Result<std::uint64_t> u64(const char* what) { return getLe<std::uint64_t>(8, what); }
  // A float32 that must be finite, widened to double.
  Result<double> f32(const char* what) {
    const std::size_t at = offset();
    Result<std::uint32_t> bits = u32(what);
    if (!bits.ok()) return bits.error();
    const float f = std::bit_cast<float>(*bits);
    if (!std::isfinite(f)) return notFinite(at, what);
    return static_cast<double>(f);
  }
  // A float64 that must be finite.
  Result<double> f64(const char* what) {
    const std::size_t at = offset();
    Result<std::uint64_t> bits = u64(what);
    if (!bits.ok()) return bits.error();
    const double d = std::bit_cast<double>(*bits);
    if (!std::isfinite(d)) return notFinite(at, what);
    return d;
  }
  Result<std::string_view> take(std::size_t n, const char* what) {
    COAB_TRY(need(n, what));
    const std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }

 private:
  static Error notFinite(std::size_t at, const char* what) {
    return errorAtByte(at, ErrorCode::kParseError, std::string(what) + " is not a finite number");
  }
  template <typename T>
  Result<T> getLe(int n, const char* what) {
    COAB_TRY(need(static_cast<std::size_t>(n), what));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(bytes_[pos_ + i])) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return static_cast<T>(v);
  }
  std::string_view bytes_;
  std::size_t base_ = 0;
  std::size_t pos_ = 0;
};

}  // namespace coab
