// AleGameId (include/asyncrl/env/ale.h): in every build, with or without the ALE.
#include <cctype>
#include <string>

#include "asyncrl/env/ale.h"

namespace asyncrl::env {

std::string AleGameId(const std::string& game) {
  std::string camel;
  bool upper = true;
  for (const char c : game) {
    if (c == '_') {
      upper = true;
      continue;
    }
    camel += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return "ALE/" + camel + "-v5";
}

}  // namespace asyncrl::env
