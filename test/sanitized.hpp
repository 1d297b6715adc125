// COOPNAV_SANITIZED: 1 in an ASan / TSan build, where searches and simulations run 10-40x slower
// (timing checks in tests are for optimised builds only), else 0.
#pragma once

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define COOPNAV_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define COOPNAV_SANITIZED 1
#endif
#endif
#ifndef COOPNAV_SANITIZED
#define COOPNAV_SANITIZED 0
#endif
