#include "exit_code.hpp"

namespace grainpile::app {
int& exitCodeStorage() {
  static int code = 0;
  return code;
}
}  // namespace grainpile::app
