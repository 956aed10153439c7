#pragma once
// The one format of a refused setting in flow/ and dem/: "NAME = VALUE is not allowed: ALLOWED",
// thrown as std::invalid_argument (main() turns it into exit status 2 with the message). The
// command line has the same text in tools/cli.hpp reject() (UsageError, "--" before the name).
#include <sstream>
#include <stdexcept>
#include <string>

namespace agglo::flow {

template <class T>
[[noreturn]] void reject_value(const std::string& name, const T& value, const std::string& allowed) {
  std::ostringstream message;
  message << name << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

}  // namespace agglo::flow
