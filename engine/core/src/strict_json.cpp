// Strict JSON parsing and schema checks (strict_json.h).
#include "coab/core/strict_json.h"

#include <new>
#include <set>
#include <vector>

namespace coab {

namespace {

using json = nlohmann::json;

// Thrown by the parse callback (caught in parseStrictJson, never escapes this file).
struct JsonShapeError {
  ErrorCode code;
  std::string message;
};

Error parseError(const std::string& message) {
  return makeError(ErrorCode::kParseError, message);
}

}  // namespace

Result<json> parseStrictJson(std::string_view text, std::uint64_t max_bytes, int max_depth) {
  if (text.size() > max_bytes) {
    return makeError(ErrorCode::kLimitExceeded,
                     "JSON text of " + std::to_string(text.size()) + " bytes is over the limit");
  }
  std::vector<std::set<std::string>> keys;  // member names seen, per open object
  auto callback = [&keys, max_depth](int depth, json::parse_event_t event, json& parsed) {
    if (depth > max_depth) {
      throw JsonShapeError{ErrorCode::kLimitExceeded,
                           "JSON nests deeper than " + std::to_string(max_depth) + " levels"};
    }
    switch (event) {
      case json::parse_event_t::object_start:
        keys.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case json::parse_event_t::key: {
        const std::string& k = parsed.get_ref<const std::string&>();
        if (!keys.empty() && !keys.back().insert(k).second) {
          throw JsonShapeError{ErrorCode::kParseError, "duplicate member \"" + k + "\""};
        }
        break;
      }
      default:
        break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), callback, /*allow_exceptions=*/true,
                       /*ignore_comments=*/false);
  } catch (const JsonShapeError& e) {
    return makeError(e.code, e.message);
  } catch (const json::parse_error& e) {
    // what() is "[json.exception.parse_error.N] parse error at line L, column C: <reason>".
    const std::string what = e.what();
    const std::size_t at_pos = what.find("parse error at ");
    return parseError("JSON: " +
                      (at_pos == std::string::npos
                           ? what
                           : what.substr(at_pos + std::string("parse error at ").size())));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "JSON: out of memory");
  } catch (const std::exception& e) {
    return parseError(std::string("JSON: ") + e.what());
  }
}

Error jsonErrorAt(const std::string& path, const std::string& message) {
  return parseError(path + ": " + message);
}

Status expectJsonObject(const json& v, const std::string& path) {
  if (!v.is_object()) {
    return jsonErrorAt(path, std::string("expected an object, found ") + v.type_name());
  }
  return Status::Ok();
}

Status checkJsonMembers(const json& object, const std::string& path,
                        std::initializer_list<std::string_view> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool ok = false;
    for (std::string_view a : allowed)
      ok = ok || it.key() == a;
    if (!ok) return jsonErrorAt(path, "unknown member \"" + it.key() + "\"");
  }
  return Status::Ok();
}

Result<const json*> jsonMember(const json& object, const char* name, const std::string& path,
                               bool required) {
  const auto it = object.find(name);
  if (it == object.end()) {
    if (required) return jsonErrorAt(path, std::string("missing member \"") + name + "\"");
    return static_cast<const json*>(nullptr);
  }
  return &*it;
}

}  // namespace coab
