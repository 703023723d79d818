// Status and StatusOr: errors that cross module boundaries as values.
//
// A Status is either OK or carries a code and a message a person can act on
// ("tensor 'encoder.fc.weight': expected shape [64, 1024], file has [64, 512]").
// Modules return Status / StatusOr<T> instead of throwing; exceptions from
// third-party libraries are caught at the boundary and converted.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace prism {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // the caller passed something malformed
  kNotFound,         // a named thing (file, tensor, task) does not exist
  kDataLoss,         // a file is truncated or corrupt
  kFailedPrecondition,
  kOutOfRange,
  kInternal,
  kUnavailable,
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: message", or "OK".
  std::string ToString() const;

  // Returns a copy whose message is "context: message" (OK stays OK).
  Status WithContext(const std::string& context) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status FailedPrecondition(std::string m) { return {StatusCode::kFailedPrecondition, std::move(m)}; }
inline Status OutOfRange(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
inline Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }

// A value or the Status that explains why there is none.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    assert(!status_.ok() && "StatusOr constructed from an OK status without a value");
    if (status_.ok()) status_ = Internal("StatusOr built from OK status without a value");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & { assert(ok()); return *value_; }
  const T& value() const& { assert(ok()); return *value_; }
  T&& value() && { assert(ok()); return std::move(*value_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace prism

// Returns early from the enclosing function when `expr` yields a non-OK Status.
#define PRISM_RETURN_IF_ERROR(expr)               \
  do {                                            \
    ::prism::Status prism_status_ = (expr);       \
    if (!prism_status_.ok()) return prism_status_; \
  } while (0)

#define PRISM_CONCAT_INNER_(a, b) a##b
#define PRISM_CONCAT_(a, b) PRISM_CONCAT_INNER_(a, b)
// PRISM_ASSIGN_OR_RETURN(auto x, MaybeX()); declares x or returns the error.
#define PRISM_ASSIGN_OR_RETURN(lhs, expr)                                   \
  auto PRISM_CONCAT_(prism_or_, __LINE__) = (expr);                         \
  if (!PRISM_CONCAT_(prism_or_, __LINE__).ok())                             \
    return PRISM_CONCAT_(prism_or_, __LINE__).status();                     \
  lhs = std::move(PRISM_CONCAT_(prism_or_, __LINE__)).value()
