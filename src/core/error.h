// One error vocabulary for every module: a code that maps to the CLI's exit status and a message
// that says where ("walk.bvh:1204:17: expected 96 values, found 95").
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace mocarc {

enum class ErrorCode {
  kInvalidInput,     // a source file or argument is malformed
  kUsage,            // a request that makes no sense (bad range, bad option value)
  kNotFound,         // no such clip, file or collection
  kConflict,         // a changed file under a name already archived
  kCorrupt,          // stored bytes fail their checksum, version or structure checks
  kIo,               // the operating system or SQLite refused
  kConnectionLost,   // the database server went away (a restart): the same work may succeed
                     // once connected again (store::Archive::reconnect)
  kToleranceMissed,  // an encoder could not meet the error target
};

struct Error {
  ErrorCode code = ErrorCode::kInvalidInput;
  std::string message;
};

inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

// A value or an error. Kept tiny on purpose: C++20 has no std::expected.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const { return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

// Success or an error, for operations with nothing to return.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design
  static Status success() { return {}; }

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { return error_; }

 private:
  Error error_;
  bool ok_ = true;
};

}  // namespace mocarc

// Returns early from the enclosing function when `expr` (a Status) failed.
#define MOCARC_RETURN_IF_ERROR(expr)                         \
  do {                                                       \
    ::mocarc::Status mocarc_status_ = (expr);                \
    if (!mocarc_status_.ok()) return mocarc_status_.error(); \
  } while (0)
