// Errors kinefit reports to its callers.
//
// Three kinds of failure (docs/notation.md): broken internal invariants assert; bad user
// input throws InputError, whose message says where (file and line or byte offset), what
// was expected and what was found; non-convergence is never an exception but a field of
// a solver's Summary.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace kinefit {

// Base of every exception kinefit throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad user input: a file, an option, a configuration that cannot work.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(message) {}

  // "FILE:LINE: message" — the form compilers use, so editors can jump to it.
  static InputError AtLine(const std::string& file, int64_t line, const std::string& message);
  // "FILE: byte OFFSET: message" — for binary files.
  static InputError AtByte(const std::string& file, int64_t offset, const std::string& message);
  // "FILE: message"
  static InputError InFile(const std::string& file, const std::string& message);
};

// The environment, not the input, stopped the run: out of memory, disk full, a file-size
// limit, an output directory another run is writing. Retrying elsewhere or later can work.
class ResourceError : public Error {
 public:
  explicit ResourceError(const std::string& message) : Error(message) {}
};

}  // namespace kinefit
