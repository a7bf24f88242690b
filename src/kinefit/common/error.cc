#include "kinefit/common/error.h"

namespace kinefit {

InputError InputError::AtLine(const std::string& file, int64_t line, const std::string& message) {
  return InputError(file + ":" + std::to_string(line) + ": " + message);
}

InputError InputError::AtByte(const std::string& file, int64_t offset, const std::string& message) {
  return InputError(file + ": byte " + std::to_string(offset) + ": " + message);
}

InputError InputError::InFile(const std::string& file, const std::string& message) {
  return InputError(file + ": " + message);
}

}  // namespace kinefit
