// Errors and the three tiers of checks (after Drake):
//   COOPNAV_THROW_UNLESS  bad user input: throws coopnav::Error with a message naming the value;
//   COOPNAV_DEMAND        always-on internal invariant: throws coopnav::InternalError;
//   COOPNAV_ASSERT        debug-only check for hot loops (compiled out with NDEBUG).
// The library never prints, exits or aborts on user input.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace coopnav {

// Bad input: a malformed file, a wrong-sized tensor, a non-finite action. The message names the
// file, field and value, so a CLI can print it as one line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A broken internal invariant: a bug in libcoopnav, not in its input.
class InternalError : public Error {
 public:
  explicit InternalError(const std::string& message) : Error("internal error: " + message) {}
};

namespace detail {
[[noreturn]] void ThrowError(const std::string& message);
[[noreturn]] void ThrowInternal(const char* condition, const char* file, int line, const std::string& message);
}  // namespace detail

}  // namespace coopnav

// Usage: COOPNAV_THROW_UNLESS(n > 0, "scenario.json: /agents: expected a positive count, got " << n);
#define COOPNAV_THROW_UNLESS(condition, message_stream)                   \
  do {                                                                    \
    if (!(condition)) {                                                   \
      std::ostringstream coopnav_error_stream_;                           \
      coopnav_error_stream_ << message_stream;                            \
      ::coopnav::detail::ThrowError(coopnav_error_stream_.str());         \
    }                                                                     \
  } while (false)

#define COOPNAV_THROW(message_stream) COOPNAV_THROW_UNLESS(false, message_stream)

#define COOPNAV_DEMAND(condition)                                                        \
  do {                                                                                   \
    if (!(condition)) ::coopnav::detail::ThrowInternal(#condition, __FILE__, __LINE__, ""); \
  } while (false)

#ifdef NDEBUG
#define COOPNAV_ASSERT(condition) ((void)0)
#else
#define COOPNAV_ASSERT(condition) COOPNAV_DEMAND(condition)
#endif
