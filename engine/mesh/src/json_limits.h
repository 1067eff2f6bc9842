// Bounded JSON nesting: a linear scan of JSON text that finds how deeply arrays and objects nest,
// run before any parser sees the text. Recursive-descent consumers of a JSON tree (tinygltf's
// conversion of "extras" into tinygltf::Value, for one) use one stack frame per level, so a file
// of 100 000 '[' would overflow the stack; this scan refuses it in O(n) time and O(1) memory.
//
// The scan knows just enough JSON to be exact about depth: brackets inside strings do not count,
// and a backslash inside a string escapes the next byte (so "\"[" is a quote and a bracket inside
// the same string). It does not validate the text; the parser that runs next reports syntax errors.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "coab/core/result.h"

namespace coab::mesh::detail {

// glTF files nest about 6 levels deep ("meshes"/[i]/"primitives"/[j]/"attributes"), extras a few
// more; 64 leaves ample room for real files and keeps any recursive walk shallow.
inline constexpr int kMaxJsonDepth = 64;

// Ok when no array/object in `text` nests deeper than `max_depth` (the top-level object is depth
// 1). Errors: kLimitExceeded naming the byte offset of the first bracket past the limit.
inline Status checkJsonNesting(std::string_view text, int max_depth = kMaxJsonDepth) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped byte cannot end the string
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '[':
      case '{':
        if (++depth > max_depth) {
          return makeError(ErrorCode::kLimitExceeded,
                           "JSON nests deeper than " + std::to_string(max_depth) +
                               " levels (byte offset " + std::to_string(i) + ")");
        }
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;  // unbalanced closers are the parser's syntax error to report
        break;
      default:
        break;
    }
  }
  return Status::Ok();
}

}  // namespace coab::mesh::detail
