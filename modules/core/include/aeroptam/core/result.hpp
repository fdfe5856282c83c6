#pragma once
// Errors as values (STYLE.md): an expected failure (bad file, bad calibration, tracking lost) is
// returned as a Result holding either the value or an Error with one human-readable line naming
// the file, the line or field and what was expected. Bugs are not Results: see AEROPTAM_CHECK.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <variant>

namespace aeroptam {

/// One clear line for the user: "<file>:<line or field>: <what was expected>".
struct Error {
  std::string message;
};

/// Builds an Error from a file (may be empty), a location (line or field, may be empty) and text.
inline Error make_error(const std::string& file, const std::string& where, const std::string& what) {
  std::string m;
  if (!file.empty()) m += file;
  if (!where.empty()) m += (m.empty() ? "" : ":") + where;
  m += (m.empty() ? "" : ": ") + what;
  return Error{std::move(m)};
}

/// Either a T or an Error. Cheap to move; value() on an error is a bug and aborts.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}      // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { check(); return std::get<0>(v_); }
  const T& value() const& { check(); return std::get<0>(v_); }
  T&& value() && { check(); return std::get<0>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    if (ok()) {
      std::fprintf(stderr, "aeroptam bug: Result::error() called on a value\n");
      std::abort();
    }
    return std::get<1>(v_);
  }

 private:
  void check() const {
    if (!ok()) {
      std::fprintf(stderr, "aeroptam bug: Result::value() called on an error: %s\n",
                   std::get<1>(v_).message.c_str());
      std::abort();
    }
  }
  std::variant<T, Error> v_;
};

/// Success or an Error, for operations with no value.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT(google-explicit-constructor)
  static Status success() { return {}; }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { return error_; }

 private:
  Error error_{};
  bool ok_ = true;
};

}  // namespace aeroptam

/// Always-on invariant check: a failure is a bug; print what and where, then abort.
#define AEROPTAM_CHECK(cond, msg)                                                            \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "aeroptam bug: %s:%d: check '%s' failed: %s\n", __FILE__, __LINE__, \
                   #cond, std::string(msg).c_str());                                         \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)
