// Strict JSON for the engine's own formats (spectrum and scene JSON, placement files): parsing
// that bounds the size and the nesting and rejects duplicate member names, and the checks every
// schema walker needs, with errors that give the member path ("models[2].instances[0].scale: ...").
//
// nlohmann::json keeps the last of duplicate members silently, and its recursive parser would let
// a file of 100,000 '[' exhaust the stack; parseStrictJson refuses both while parsing.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "coab/core/result.h"

namespace coab {

// Parses `text`. Errors: kLimitExceeded (over max_bytes, nesting over max_depth, out of memory),
// kParseError ("JSON: line L, column C: <reason>", or a duplicate member "duplicate member "x"").
Result<nlohmann::json> parseStrictJson(std::string_view text, std::uint64_t max_bytes,
                                       int max_depth);

// kParseError "<path>: <message>".
Error jsonErrorAt(const std::string& path, const std::string& message);

// Ok when `v` is an object; else "<path>: expected an object, found <type>".
Status expectJsonObject(const nlohmann::json& v, const std::string& path);

// Ok when every member of `object` is in `allowed`; else "<path>: unknown member "x"".
Status checkJsonMembers(const nlohmann::json& object, const std::string& path,
                        std::initializer_list<std::string_view> allowed);

// The member `name` of `object`, or null when it is absent and not `required` (absent and
// required: "<path>: missing member "name"").
Result<const nlohmann::json*> jsonMember(const nlohmann::json& object, const char* name,
                                         const std::string& path, bool required);

}  // namespace coab
