// UTF-8 validation for names stored in or read from files (spectrum sources, mesh names).
#pragma once

#include <string_view>

namespace coab {

// True when `text` is valid UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool isValidUtf8(std::string_view text);

}  // namespace coab
