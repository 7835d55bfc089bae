// Text that came from outside (a model file's element names, a converter's error output, a
// robot's name) made safe to store in protobuf strings (which must be UTF-8) and to log.
// Thread safety: pure functions.
#ifndef COVPLAN_CORE_UTIL_UTF8_H_
#define COVPLAN_CORE_UTIL_UTF8_H_

#include <cstddef>
#include <string>
#include <string_view>

namespace covplan {

// True when `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most
// U+10FFFF).
bool IsValidUtf8(std::string_view s);

// `s` with every byte that is not part of a well-formed UTF-8 sequence written as "\xNN", cut
// to at most `max_bytes` (on a character boundary, with "…" appended when cut; 0: no limit).
std::string ToValidUtf8(std::string_view s, size_t max_bytes = 0);

// For one log line: ToValidUtf8, with control characters (newlines included) written as
// "\n", "\r", "\t" or "\xNN" and backslashes doubled, so a value cannot forge a line.
std::string EscapeForLog(std::string_view s, size_t max_bytes = 256);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_UTF8_H_
