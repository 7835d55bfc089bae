#include "core/util/utf8.h"

#include "absl/strings/str_format.h"

namespace covplan {
namespace {

// Length of the well-formed UTF-8 sequence at s[i], or 0 (RFC 3629, section 4).
size_t SequenceLength(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  size_t n;
  unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;  // no overlong forms
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;  // at most U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size() || b(1) < lo || b(1) > hi) return 0;
  for (size_t k = 2; k < n; ++k) {
    if (b(k) < 0x80 || b(k) > 0xBF) return 0;
  }
  return n;
}

std::string Clean(std::string_view s, size_t max_bytes, bool for_log) {
  std::string out;
  out.reserve(std::min(s.size(), max_bytes == 0 ? s.size() : max_bytes) + 8);
  for (size_t i = 0; i < s.size();) {
    const size_t n = SequenceLength(s, i);
    std::string piece;
    if (n == 0) {
      piece = absl::StrFormat("\\x%02X", static_cast<unsigned char>(s[i]));
    } else if (for_log && n == 1 && (s[i] < 0x20 || s[i] == 0x7F || s[i] == '\\')) {
      switch (s[i]) {
        case '\n':
          piece = "\\n";
          break;
        case '\r':
          piece = "\\r";
          break;
        case '\t':
          piece = "\\t";
          break;
        case '\\':
          piece = "\\\\";
          break;
        default:
          piece = absl::StrFormat("\\x%02X", static_cast<unsigned char>(s[i]));
      }
    } else {
      piece.assign(s.substr(i, n));
    }
    if (max_bytes > 0 && out.size() + piece.size() > max_bytes) {
      out += "…";
      return out;
    }
    out += piece;
    i += n == 0 ? 1 : n;
  }
  return out;
}

}  // namespace

bool IsValidUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const size_t n = SequenceLength(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string ToValidUtf8(std::string_view s, size_t max_bytes) {
  if (max_bytes == 0 && IsValidUtf8(s)) return std::string(s);
  return Clean(s, max_bytes, /*for_log=*/false);
}

std::string EscapeForLog(std::string_view s, size_t max_bytes) {
  return Clean(s, max_bytes, /*for_log=*/true);
}

}  // namespace covplan
