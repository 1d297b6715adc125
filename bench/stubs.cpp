// Suites not written yet report that plainly instead of a number. Remove a stub when its
// suite's file (bench/<suite>_bench.cpp) lands.
#include "bench/bench.hpp"
#include "coopnav/core/error.hpp"

namespace coopnav::bench {

nlohmann::json RunNnBench(const BenchOptions&) { COOPNAV_THROW("the nn benchmark is not built yet"); }

}  // namespace coopnav::bench
