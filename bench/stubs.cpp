// Suites not written yet report that plainly instead of a number. Remove a stub when its
// suite's file (bench/<suite>_bench.cpp) lands.
#include "bench/bench.hpp"
#include "coopnav/core/error.hpp"

namespace coopnav::bench {

// Every suite (env, nn, update) has its own file now.

}  // namespace coopnav::bench
