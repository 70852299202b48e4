// eigenquad/result.hpp: the error convention of the whole library.
//
// Every public function that can fail on user input returns Result<T>: either a value or
// an Error carrying a stable code and one human sentence that says what was wrong and
// where ("line 12: face references vertex 9001 but the file has 8000 vertices").
// Programming errors (broken invariants inside the library) may assert; user input never does.
// The core never throws across its API, so it behaves the same natively and in WebAssembly.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace eigenquad {

// Stable codes. The CLI exits with exitCode(code); the WASM layer maps them to
// EigenquadError.code (the lowerCamel name from errorCodeName). Append only.
enum class ErrorCode : int {
  Ok = 0,
  Io = 1,                  // file cannot be opened, read or written
  UnknownFormat = 2,       // extension/content matches no supported format
  Empty = 3,               // no bytes, or no data where data is required
  Truncated = 4,           // data ends before the header says it should
  BadHeader = 5,           // malformed header, unknown keyword, bad magic
  BadCount = 6,            // counts that are negative, inconsistent or impossible for the file size
  BadNumber = 7,           // a token that is not a number where one is required
  NonFiniteCoordinate = 8, // NaN or infinity in a vertex position
  IndexOutOfRange = 9,     // a face refers to a vertex that does not exist
  BadFace = 10,            // a face with fewer than 3 vertices, or otherwise malformed
  TooLarge = 11,           // exceeds a configured limit (vertices, faces, memory)
  NotClosed = 12,          // a stage needs a closed surface
  NonManifold = 13,        // a stage needs a manifold surface
  NotOriented = 14,        // a stage needs consistently oriented faces
  InvalidArgument = 15,    // a parameter out of its range
  Unsupported = 16,        // a valid input the library cannot handle (yet)
  Cancelled = 17,          // the progress callback asked to stop
  NumericalFailure = 18,   // factorization failed, solver did not converge, NaN appeared
  Internal = 19,           // a self-check of the library failed (a bug: please report)
};

// lowerCamel name of a code, e.g. "indexOutOfRange"; used in JSON and by the WASM layer.
const char* errorCodeName(ErrorCode code);

// Process exit status for a code: 0 for Ok, otherwise 10 + code, so every error kind has its
// own status and none collides with CLI11's usage errors (which exit 105-109) or shell codes.
inline int exitCode(ErrorCode code) {
  return code == ErrorCode::Ok ? 0 : 10 + static_cast<int>(code);
}

struct Error {
  ErrorCode code = ErrorCode::Internal;
  std::string message;  // one sentence, no trailing newline
};

// Either a T or an Error. Minimal std::expected for C++17.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
  Result(Error error) : error_(std::move(error)) {}      // NOLINT: implicit by design
  Result(ErrorCode code, std::string message) : error_(Error{code, std::move(message)}) {}

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }

  const T& value() const& { assert(ok()); return *value_; }
  T& value() & { assert(ok()); return *value_; }
  T&& value() && { assert(ok()); return std::move(*value_); }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { assert(!ok()); return error_; }

 private:
  std::optional<T> value_;
  Error error_;
};

// Result of an operation with no value.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  Status(ErrorCode code, std::string message) : error_(Error{code, std::move(message)}), ok_(false) {}
  static Status success() { return {}; }

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { assert(!ok_); return error_; }

 private:
  Error error_;
  bool ok_ = true;
};

}  // namespace eigenquad
