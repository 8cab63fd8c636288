// Errors that reach the user.
//
// Bad user input throws a subclass of shearlab::Error whose message is one
// line: what is wrong, where (file, key, frame), and how to fix it. The CLI
// prints it as "shearlab: error: <message>" and exits non-zero. Numerical
// outcomes that are not bugs (rejected vectors, a lost particle) are not
// errors: they are reported in the Summary a computation returns.
#pragma once

#include <stdexcept>
#include <string>

namespace shearlab {

/// Base of every user-facing error. what() is a single line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
};

/// A configuration key has a wrong type, an out-of-range value, or is unknown.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// An input file or folder is missing, unreadable, truncated or inconsistent.
class InputError : public Error {
 public:
  using Error::Error;
};

/// An output cannot be written (exists without --force, disk, permissions).
class OutputError : public Error {
 public:
  using Error::Error;
};

/// A run that cannot give a valid result: a preparation stage that did not
/// finish within its limit, a series that became non-finite. What was
/// written so far is kept.
class RunError : public Error {
 public:
  using Error::Error;
};

/// Joins parts into one line (newlines in parts are replaced by spaces).
std::string one_line(const std::string& text);

}  // namespace shearlab
