// Suites not written yet report that plainly instead of a number. Remove a stub when its
// suite's file (bench/<suite>_bench.cpp) lands.
#include "bench/bench.hpp"
#include "coopnav/core/error.hpp"

namespace coopnav::bench {

nlohmann::json RunEnvBench(const BenchOptions&) { COOPNAV_THROW("the env benchmark is not built yet"); }
nlohmann::json RunUpdateBench(const BenchOptions&) { COOPNAV_THROW("the update benchmark is not built yet"); }

}  // namespace coopnav::bench
