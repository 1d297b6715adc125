#include "coopnav/core/error.hpp"

namespace coopnav::detail {

void ThrowError(const std::string& message) { throw Error(message); }

void ThrowInternal(const char* condition, const char* file, int line, const std::string& message) {
  std::ostringstream s;
  s << "condition '" << condition << "' failed at " << file << ":" << line;
  if (!message.empty()) s << ": " << message;
  throw InternalError(s.str());
}

}  // namespace coopnav::detail
