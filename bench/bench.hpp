// Benchmarks behind `coopnav-bench`. Each suite returns one JSON object, e.g. {"env": {...}},
// that the driver merges and prints. Timings are medians over repeats, single thread unless noted.
#pragma once

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <vector>

namespace coopnav::bench {

struct BenchOptions {
  int repeats = 5;      // timed repeats; the median is reported
  bool quick = false;   // smaller workloads (used by the test suite's smoke run)
};

nlohmann::json RunEnvBench(const BenchOptions& options);
nlohmann::json RunNnBench(const BenchOptions& options);
nlohmann::json RunUpdateBench(const BenchOptions& options);
nlohmann::json RunTrainBench(const BenchOptions& options);

inline double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Wall-clock seconds of one call of `f`.
template <typename F>
double TimeSeconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace coopnav::bench
