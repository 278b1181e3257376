#pragma once
// Result<T>: a value or a user-readable error, returned across every library boundary
// (STYLE.md 6). Messages start lower-case and have no final period.

#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace handeye {

/// An error with a message a user can read, e.g. "mask 'a.png' is 640x480 but its image is 320x240".
struct Error {
  std::string message;
};

/// Makes an Error; use as `return handeye::fail("...")` from a function returning Result<T>.
inline Error fail(std::string message) { return Error{std::move(message)}; }

/// Either a T or an Error. Accessing value() on an error is a programming mistake (asserts).
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : m_v(std::in_place_index<0>, std::move(value)) {}
  Result(Error error) : m_v(std::in_place_index<1>, std::move(error)) {}

  /// True when the result holds a value.
  bool ok() const { return m_v.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// The value; only valid when ok().
  T& value() & { return std::get<0>(m_v); }
  const T& value() const& { return std::get<0>(m_v); }
  T&& value() && { return std::get<0>(std::move(m_v)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  /// The error; only valid when !ok().
  const Error& error() const { return std::get<1>(m_v); }
  /// The error message, or an empty string when ok().
  std::string message() const { return ok() ? std::string() : error().message; }

 private:
  std::variant<T, Error> m_v;
};

/// Result of an operation that returns nothing on success.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : m_error(std::move(error)) {}
  bool ok() const { return !m_error.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return *m_error; }
  std::string message() const { return ok() ? std::string() : m_error->message; }

 private:
  std::optional<Error> m_error;
};

/// Success for Result<void>.
inline Result<void> success() { return {}; }

}  // namespace handeye

/// Propagates an error: `HANDEYE_TRY(r, expr);` declares `r` or returns its error.
#define HANDEYE_TRY(var, expr)                       \
  auto var = (expr);                                 \
  if (!var.ok()) return ::handeye::Error{var.error()}
