#include "asyncrl/util/error.h"

namespace asyncrl::detail {

void FailCheck(const char* file, int line, const std::string& message) {
  throw InternalError(Format(file, ":", line, ": ", message));
}

}  // namespace asyncrl::detail
