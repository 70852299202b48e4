// detail/text_scan.hpp: byte-level helpers shared by the mesh readers (private).
//
// Everything works on std::string_view and never reads past its end: the input may hold
// NUL bytes, lack a final newline, use CRLF, or be arbitrary garbage. Nothing here throws or
// allocates (apart from the message helpers).
#pragma once

#include <clocale>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace eigenquad::detail {

// Blank = whitespace inside a line. '\r' counts as blank, which makes CRLF files work
// without special cases ('\n' alone ends a line).
inline bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
inline bool isSpace(char c) { return isBlank(c) || c == '\n'; }

inline char toLowerAscii(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

inline bool equalsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (toLowerAscii(a[i]) != toLowerAscii(b[i])) return false;
  return true;
}

inline bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

inline bool allSpace(std::string_view s) {
  for (char c : s)
    if (!isSpace(c)) return false;
  return true;
}

// A UTF-8 byte order mark some editors put in front of text files.
inline std::string_view skipBom(std::string_view s) {
  if (startsWith(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
  return s;
}

// Next blank-separated token of a single line; advances `rest` past it. Empty at the end.
inline std::string_view nextToken(std::string_view& rest) {
  std::size_t i = 0;
  while (i < rest.size() && isBlank(rest[i])) ++i;
  std::size_t j = i;
  while (j < rest.size() && !isBlank(rest[j])) ++j;
  std::string_view token = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return token;
}

// Iterates over the lines of a buffer. A line excludes its '\n'; the last line may lack one.
class LineCursor {
 public:
  explicit LineCursor(std::string_view data, std::size_t firstLineNumber = 1)
      : data_(data), nextLine_(firstLineNumber) {}

  bool next(std::string_view& line) {
    if (pos_ >= data_.size()) return false;
    const char* begin = data_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', data_.size() - pos_);
    std::size_t len = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : data_.size() - pos_;
    line = std::string_view(begin, len);
    hadNewline_ = nl != nullptr;
    pos_ += len + (nl ? 1 : 0);
    lineNumber_ = nextLine_++;
    return true;
  }

  std::size_t lineNumber() const { return lineNumber_; }      // of the line last returned
  bool lastHadNewline() const { return hadNewline_; }
  std::size_t remainingBytes() const { return data_.size() - pos_; }  // after the last line returned
  std::size_t offset() const { return pos_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::size_t nextLine_ = 1;
  std::size_t lineNumber_ = 0;
  bool hadNewline_ = false;
};

// Whitespace-separated tokens across lines, remembering the line of each token.
class TokenCursor {
 public:
  explicit TokenCursor(std::string_view data, std::size_t firstLineNumber = 1)
      : data_(data), line_(firstLineNumber) {}

  bool next(std::string_view& token) {
    while (pos_ < data_.size() && isSpace(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= data_.size()) return false;
    std::size_t start = pos_;
    while (pos_ < data_.size() && !isSpace(data_[pos_])) ++pos_;
    token = data_.substr(start, pos_ - start);
    tokenLine_ = line_;
    return true;
  }

  // Skips to just after the next '\n' (e.g. the free-form name after STL's "solid").
  void skipRestOfLine() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
    if (pos_ < data_.size()) {
      ++pos_;
      ++line_;
    }
  }

  std::size_t tokenLine() const { return tokenLine_; }  // line of the token last returned
  std::size_t currentLine() const { return line_; }     // line the cursor is on now

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t tokenLine_ = 1;
};

// ---- numbers --------------------------------------------------------------------------

constexpr std::size_t kMaxNumberLength = 64;

// The decimal point strtod expects under the current C locale ('.' unless the host program
// called setlocale). Files always use '.', so parseDouble translates.
inline char localeDecimalPoint() {
  const std::lconv* lc = std::localeconv();
  if (lc && lc->decimal_point && lc->decimal_point[0] && !lc->decimal_point[1]) return lc->decimal_point[0];
  return '.';
}

// Parses a whole token as a double (C syntax: decimal, exponent, inf, nan, hex). Exact:
// strtod rounds correctly. Overflow gives +-inf, which callers reject with isfinite.
inline bool parseDouble(std::string_view token, double& out, char decimalPoint) {
  const std::size_t n = token.size();
  if (n == 0 || n > kMaxNumberLength) return false;
  char buf[kMaxNumberLength + 1];
  for (std::size_t i = 0; i < n; ++i) {
    char c = token[i];
    if (c == '.') {
      c = decimalPoint;
    } else if (c == decimalPoint || c == '\0' || isSpace(c)) {
      return false;  // ',' in a ',' locale, or bytes strtod would stop at or skip
    }
    buf[i] = c;
  }
  buf[n] = '\0';
  char* end = nullptr;
  out = std::strtod(buf, &end);
  return end == buf + n;
}

enum class IntParse { Ok, NotInteger, Overflow };

// Parses a whole token as a decimal int64 with an optional sign.
inline IntParse parseInt64(std::string_view token, int64_t& out) {
  std::size_t i = 0;
  const std::size_t n = token.size();
  bool negative = false;
  if (i < n && (token[i] == '+' || token[i] == '-')) {
    negative = token[i] == '-';
    ++i;
  }
  if (i == n) return IntParse::NotInteger;
  const uint64_t limit = negative ? (uint64_t{1} << 63) : (uint64_t{1} << 63) - 1;
  uint64_t value = 0;
  bool overflow = false;
  for (; i < n; ++i) {
    const char c = token[i];
    if (c < '0' || c > '9') return IntParse::NotInteger;
    const unsigned digit = static_cast<unsigned>(c - '0');
    if (value > (limit - digit) / 10) overflow = true;  // keep scanning: "12x" is NotInteger
    else value = value * 10 + digit;
  }
  if (overflow) return IntParse::Overflow;
  if (negative) out = value == (uint64_t{1} << 63) ? INT64_MIN : -static_cast<int64_t>(value);
  else out = static_cast<int64_t>(value);
  return IntParse::Ok;
}

// ---- messages -------------------------------------------------------------------------

// A token as it may appear in a message: at most 32 bytes, non-printable bytes as \xNN.
inline std::string quoteToken(std::string_view token) {
  static const char* hex = "0123456789abcdef";
  std::string s = "'";
  const std::size_t shown = token.size() > 32 ? 32 : token.size();
  for (std::size_t i = 0; i < shown; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'' && c != '\\') {
      s += static_cast<char>(c);
    } else {
      s += "\\x";
      s += hex[c >> 4];
      s += hex[c & 15];
    }
  }
  if (shown < token.size()) s += "...";
  s += "'";
  return s;
}

inline void appendPiece(std::string& s, std::string_view v) { s += v; }
inline void appendPiece(std::string& s, const char* v) { s += v; }
inline void appendPiece(std::string& s, const std::string& v) { s += v; }
inline void appendPiece(std::string& s, char v) { s += v; }
template <class T>
inline void appendPiece(std::string& s, T v) {
  static_assert(std::is_integral_v<T>, "cat() formats integers only (doubles would depend on the locale)");
  s += std::to_string(v);
}

// cat("line ", 12, ": bad") -> "line 12: bad". Locale-independent (integers only).
template <class... Args>
std::string cat(const Args&... args) {
  std::string s;
  (appendPiece(s, args), ...);
  return s;
}

// ---- binary ---------------------------------------------------------------------------

// Loads unsigned integers of 1, 2, 4 or 8 bytes in a given byte order, independent of the
// host's byte order. The caller checks bounds.
inline uint64_t loadUnsigned(const unsigned char* p, std::size_t size, bool bigEndian) {
  uint64_t v = 0;
  if (bigEndian) {
    for (std::size_t i = 0; i < size; ++i) v = (v << 8) | p[i];
  } else {
    for (std::size_t i = size; i-- > 0;) v = (v << 8) | p[i];
  }
  return v;
}

inline float loadFloat(const unsigned char* p, bool bigEndian) {
  const uint32_t bits = static_cast<uint32_t>(loadUnsigned(p, 4, bigEndian));
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

inline double loadDouble(const unsigned char* p, bool bigEndian) {
  const uint64_t bits = loadUnsigned(p, 8, bigEndian);
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}

}  // namespace eigenquad::detail
