#pragma once
// Typed exceptions for API edges; main() maps each kind to an exit code.
// Expected failures (lost tracking, a failed PnP) are return values, not exceptions.

#include <stdexcept>
#include <string>

namespace monotag {

enum class ErrorKind {
  kRun = 1,     // a run failed for reasons other than its inputs
  kConfig = 2,  // bad usage, configuration or calibration content
  kIo = 3,      // unreadable/unwritable file, bad recording data
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const { return static_cast<int>(kind_); }

 private:
  ErrorKind kind_;
};

class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& message) : Error(ErrorKind::kConfig, message) {}
};

class IoError : public Error {
 public:
  explicit IoError(const std::string& message) : Error(ErrorKind::kIo, message) {}
};

class RunError : public Error {
 public:
  explicit RunError(const std::string& message) : Error(ErrorKind::kRun, message) {}
};

// Broken invariants are programming errors: they throw with file:line.
[[noreturn]] void ThrowInvariant(const char* file, int line, const std::string& message);

}  // namespace monotag

#define MONOTAG_CHECK(condition, message)                                  \
  do {                                                                     \
    if (!(condition)) ::monotag::ThrowInvariant(__FILE__, __LINE__, (message)); \
  } while (false)
