// Bounded text tokenizer shared by the PLY, OFF and STL readers (internal header).
//
// The scanner walks a byte buffer that is already in memory. It never reads outside the buffer,
// never allocates, and every call either consumes at least one byte or reports the end, so loops
// over it are bounded by the buffer size. It counts lines (LF; a CR before the LF is treated as
// whitespace, so CRLF files work) for error messages.
//
// Numbers are parsed with std::from_chars: no locale, no errno, no silent partial parses. A number
// token must be consumed completely ("1.5x" is rejected), and values that are not finite ("nan",
// "inf") or that do not fit the destination type are rejected with a distinct reason.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace coab::mesh::detail {

// ASCII whitespace as the three formats use it (space, tab, CR, LF, VT, FF).
inline bool isTextSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Case-insensitive ASCII comparison (for STL keywords).
inline bool equalsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i];
    char y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// Why a token is not a usable number.
enum class NumberError {
  kNone,        // parsed
  kSyntax,      // not a number, or trailing characters after one
  kOutOfRange,  // a number, but outside the destination type's range
  kNotFinite,   // nan or inf
};

// A phrase for messages: "is not a number", "is out of range", "is not finite".
inline const char* numberErrorText(NumberError error) {
  switch (error) {
    case NumberError::kNone:
      return "is a number";
    case NumberError::kSyntax:
      return "is not a number";
    case NumberError::kOutOfRange:
      return "is out of range";
    case NumberError::kNotFinite:
      return "is not finite";
  }
  return "is not a number";
}

namespace text_internal {
// from_chars does not accept a leading '+'; the formats' writers sometimes emit one.
inline const char* skipPlus(const char* first, const char* last) {
  if (first != last && *first == '+' && last - first > 1 && first[1] != '-' && first[1] != '+') {
    return first + 1;
  }
  return first;
}
}  // namespace text_internal

// Parses the whole token as a decimal floating-point number into `out` (float or double).
// Rejects non-finite values, values beyond the destination's largest finite magnitude, and values
// that underflow even double. `out` is written only on success.
template <typename Real>
NumberError parseReal(std::string_view token, Real& out) {
  static_assert(std::is_floating_point_v<Real>);
  const char* last = token.data() + token.size();
  const char* first = text_internal::skipPlus(token.data(), last);
  if (first == last) return NumberError::kSyntax;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, value, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    return ptr == last ? NumberError::kOutOfRange : NumberError::kSyntax;
  }
  if (ec != std::errc() || ptr != last) return NumberError::kSyntax;
  if (!std::isfinite(value)) return NumberError::kNotFinite;
  if (std::fabs(value) > static_cast<double>(std::numeric_limits<Real>::max())) {
    return NumberError::kOutOfRange;
  }
  out = static_cast<Real>(value);
  return NumberError::kNone;
}

// Parses the whole token as a base-10 integer of type Int. `out` is written only on success.
template <typename Int>
NumberError parseInteger(std::string_view token, Int& out) {
  static_assert(std::is_integral_v<Int>);
  const char* last = token.data() + token.size();
  const char* first = text_internal::skipPlus(token.data(), last);
  if (first == last) return NumberError::kSyntax;
  Int value = 0;
  const auto [ptr, ec] = std::from_chars(first, last, value, 10);
  if (ec == std::errc::result_out_of_range) {
    return ptr == last ? NumberError::kOutOfRange : NumberError::kSyntax;
  }
  if (ec != std::errc() || ptr != last) return NumberError::kSyntax;
  out = value;
  return NumberError::kNone;
}

// The token quoted for a message: 'abc'. At most 32 bytes are shown (then "..."); bytes outside
// printable ASCII are written as \xNN so a binary file never puts raw bytes into a message.
inline std::string quoteToken(std::string_view token) {
  static constexpr std::size_t kShown = 32;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  const std::size_t shown = token.size() < kShown ? token.size() : kShown;
  for (std::size_t i = 0; i < shown; ++i) {
    const auto byte = static_cast<unsigned char>(token[i]);
    if (byte >= 0x20 && byte < 0x7f) {
      out += static_cast<char>(byte);
    } else {
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
  }
  if (shown < token.size()) out += "...";
  out += "'";
  return out;
}

// Splits one line (already cut out of the buffer) into whitespace-separated tokens.
class LineTokens {
 public:
  explicit LineTokens(std::string_view line) : rest_(line) {}

  // The next token, or an empty view when the line has no more.
  std::string_view next() {
    std::size_t i = 0;
    while (i < rest_.size() && isTextSpace(rest_[i]))
      ++i;
    std::size_t j = i;
    while (j < rest_.size() && !isTextSpace(rest_[j]))
      ++j;
    const std::string_view token = rest_.substr(i, j - i);
    rest_.remove_prefix(j);
    return token;
  }

  // True when only whitespace is left.
  bool empty() const {
    for (char c : rest_) {
      if (!isTextSpace(c)) return false;
    }
    return true;
  }

  // What is left of the line, leading whitespace removed.
  std::string_view rest() const {
    std::size_t i = 0;
    while (i < rest_.size() && isTextSpace(rest_[i]))
      ++i;
    return rest_.substr(i);
  }

 private:
  std::string_view rest_;
};

// A cursor over a text buffer with line counting. `comment` (0 = none) starts a comment that runs
// to the end of its line; comments are skipped like whitespace by nextToken() and removed from
// the lines returned by nextContentLine().
class TextScanner {
 public:
  explicit TextScanner(std::string_view text, char comment = '\0')
      : text_(text), comment_(comment) {}

  std::size_t offset() const { return pos_; }                    // byte offset of the cursor
  std::size_t remaining() const { return text_.size() - pos_; }  // bytes from the cursor to the end
  bool atEnd() const { return pos_ >= text_.size(); }
  std::size_t line() const { return line_; }             // 1-based line of the cursor
  std::size_t tokenLine() const { return token_line_; }  // line of the last token or line read

  // Skips whitespace (crossing line ends) and comments.
  void skipSpace() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (isTextSpace(c)) {
        ++pos_;
      } else if (comment_ != '\0' && c == comment_) {
        skipToLineEnd();
      } else {
        break;
      }
    }
  }

  // The next whitespace-separated token (crossing line ends), or an empty view at the end.
  std::string_view nextToken() {
    skipSpace();
    token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (isTextSpace(c) || (comment_ != '\0' && c == comment_)) break;
      ++pos_;
    }
    return text_.substr(start, pos_ - start);
  }

  // Moves the cursor to the start of the next line (or the end), skipping the rest of this one.
  void skipToLineEnd() {
    while (pos_ < text_.size() && text_[pos_] != '\n')
      ++pos_;
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  // The rest of the current line without its LF (and without a CR before the LF); the cursor
  // moves to the start of the next line. Returns false (and leaves `out` empty) at the end.
  bool nextLine(std::string_view& out) {
    out = {};
    if (pos_ >= text_.size()) return false;
    token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n')
      ++pos_;
    std::size_t end = pos_;
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    if (end > start && text_[end - 1] == '\r') --end;
    out = text_.substr(start, end - start);
    return true;
  }

  // The next line that holds something other than whitespace and comments, with its comment
  // removed. Returns false at the end. tokenLine() is that line's number.
  bool nextContentLine(std::string_view& out) {
    std::string_view raw;
    while (nextLine(raw)) {
      if (comment_ != '\0') {
        const std::size_t hash = raw.find(comment_);
        if (hash != std::string_view::npos) raw = raw.substr(0, hash);
      }
      if (!LineTokens(raw).empty()) {
        out = raw;
        return true;
      }
    }
    out = {};
    return false;
  }

 private:
  std::string_view text_;
  char comment_ = '\0';
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

// a * b, saturating at the largest uint64 instead of wrapping (for "count x record size" checks).
inline std::uint64_t saturatingMul(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) {
    return std::numeric_limits<std::uint64_t>::max();
  }
  return a * b;
}

// a + b, saturating at the largest uint64.
inline std::uint64_t saturatingAdd(std::uint64_t a, std::uint64_t b) {
  return b > std::numeric_limits<std::uint64_t>::max() - a
             ? std::numeric_limits<std::uint64_t>::max()
             : a + b;
}

}  // namespace coab::mesh::detail
