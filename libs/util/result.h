// The one error model of softarm (docs/architecture.md "Errors"): a failure a caller can
// act on is a value, Result<T> (a T or an Error) or Status (Result<void>); exceptions are
// left for broken preconditions (a bug in the caller), and exit codes are chosen only in
// a `main` or a command's entry, from Error::exit_code().
//
// Contract: header-only value types, no I/O. Accessing value() of a Result that holds an
// Error (or error() of one that holds a value) is a broken precondition and aborts via
// assert in debug builds; in release it is undefined, so check ok() first. Nothing here
// blocks or throws (except std::bad_alloc).
#ifndef SOFTARM_LIBS_UTIL_RESULT_H_
#define SOFTARM_LIBS_UTIL_RESULT_H_

#include <cassert>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

namespace softarm::util {

enum class ErrorCode {
  kBadInput,     // a key, flag, file content or message the caller gave is wrong
  kNotFound,     // a file, run, topic peer or policy named by the caller is not there
  kIo,           // the system refused: disk full, permission, a pipe closed
  kBusy,         // someone else holds it: a run's lock, a rig's client, a learner's run
  kUnavailable,  // not now: a peer did not answer in time, a driver stalled
  kInternal,     // a bug or an impossible state reached; report it
};

// "bad_input", "not_found", "io", "busy", "unavailable", "internal".
constexpr std::string_view ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadInput:
      return "bad_input";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kBusy:
      return "busy";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "internal";
}

// The process exit code of the convention (services/common/command_line.h): 2 for what
// the user must fix in what they gave (bad input, a missing file they named), 3 for
// "someone else holds it", 1 for everything else.
constexpr int ExitCodeOf(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadInput:
    case ErrorCode::kNotFound:
      return 2;
    case ErrorCode::kBusy:
      return 3;
    case ErrorCode::kIo:
    case ErrorCode::kUnavailable:
    case ErrorCode::kInternal:
      return 1;
  }
  return 1;
}

class Error {
 public:
  Error(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

  ErrorCode code() const { return code_; }
  // Names the key, file and line, field or peer, as a user would need to fix it.
  const std::string& message() const { return message_; }
  int exit_code() const { return ExitCodeOf(code_); }

  // The same error with "context: " in front (a file name, the command's step).
  Error WithContext(std::string_view context) const& {
    return Error(code_, std::string(context) + ": " + message_);
  }
  Error WithContext(std::string_view context) && {
    message_.insert(0, std::string(context) + ": ");
    return std::move(*this);
  }

 private:
  ErrorCode code_;
  std::string message_;
};

inline Error BadInput(std::string message) { return {ErrorCode::kBadInput, std::move(message)}; }
inline Error NotFound(std::string message) { return {ErrorCode::kNotFound, std::move(message)}; }
inline Error IoError(std::string message) { return {ErrorCode::kIo, std::move(message)}; }
inline Error Busy(std::string message) { return {ErrorCode::kBusy, std::move(message)}; }
inline Error Unavailable(std::string message) {
  return {ErrorCode::kUnavailable, std::move(message)};
}
inline Error Internal(std::string message) { return {ErrorCode::kInternal, std::move(message)}; }

template <class T>
class [[nodiscard]] Result {
 public:
  using value_type = T;
  // Implicit both ways, so that `return value;` and `return BadInput(...);` both read
  // naturally in a function returning Result<T>.
  Result(T value) : data_(std::in_place_index<0>, std::move(value)) {}      // NOLINT
  Result(Error error) : data_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const { return data_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(data_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(data_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(data_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const& {
    assert(!ok());
    return std::get<1>(data_);
  }
  Error&& error() && {
    assert(!ok());
    return std::get<1>(std::move(data_));
  }

  template <class U>
  T value_or(U&& fallback) const& {
    return ok() ? value() : static_cast<T>(std::forward<U>(fallback));
  }

 private:
  std::variant<T, Error> data_;
};

// Success or an Error, for operations without a value.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), failed_(true) {}  // NOLINT

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const Error& error() const& {
    assert(failed_);
    return error_;
  }
  Error&& error() && {
    assert(failed_);
    return std::move(error_);
  }

 private:
  Error error_{ErrorCode::kInternal, ""};
  bool failed_ = false;
};

using Status = Result<void>;

inline Status OkStatus() { return {}; }

}  // namespace softarm::util

// Returns the error of `expr` (a Result or Status) from the enclosing function.
#define SOFTARM_RETURN_IF_ERROR(expr)                           \
  do {                                                          \
    if (auto softarm_status_ = (expr); !softarm_status_.ok()) { \
      return std::move(softarm_status_).error();                \
    }                                                           \
  } while (false)

#define SOFTARM_RESULT_CONCAT_INNER_(a, b) a##b
#define SOFTARM_RESULT_CONCAT_(a, b) SOFTARM_RESULT_CONCAT_INNER_(a, b)
// `SOFTARM_ASSIGN_OR_RETURN(auto x, Parse(text));` declares x from the value, or returns
// the error from the enclosing function.
#define SOFTARM_ASSIGN_OR_RETURN(lhs, expr)                                      \
  auto SOFTARM_RESULT_CONCAT_(softarm_result_, __LINE__) = (expr);               \
  if (!SOFTARM_RESULT_CONCAT_(softarm_result_, __LINE__).ok()) {                 \
    return std::move(SOFTARM_RESULT_CONCAT_(softarm_result_, __LINE__)).error(); \
  }                                                                              \
  lhs = std::move(SOFTARM_RESULT_CONCAT_(softarm_result_, __LINE__)).value()

#endif  // SOFTARM_LIBS_UTIL_RESULT_H_
