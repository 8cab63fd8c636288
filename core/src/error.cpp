#include "shearlab/core/error.hpp"

namespace shearlab {

std::string one_line(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

Error::Error(const std::string& message) : std::runtime_error(one_line(message)) {}

}  // namespace shearlab
