// Shared by the libFuzzer targets: a loader may only ever fail with coopnav::Error. An
// InternalError (a broken invariant reached from input) or any other exception is a finding, so
// it escapes to libFuzzer, which reports it as a crash and saves the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "coopnav/core/error.hpp"

#define COOPNAV_FUZZ_GUARD(body)                                     \
  try {                                                              \
    body                                                             \
  } catch (const ::coopnav::InternalError&) {                        \
    throw;                                                           \
  } catch (const ::coopnav::Error& e) {                              \
    /* A rejected input must say where: never an empty message. */   \
    if (std::string(e.what()).empty()) std::abort();                 \
  }
