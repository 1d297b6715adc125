// coopnav-bench (env | nn | update | train | all) [--json OUT.json] [--repeats N] [--quick]
#include <CLI/CLI.hpp>
#include <iostream>

#include "bench/bench.hpp"
#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"

int main(int argc, char** argv) {
  CLI::App app{"libcoopnav benchmarks: medians on this machine"};
  std::string suite;
  std::string json_path;
  coopnav::bench::BenchOptions options;
  app.add_option("suite", suite, "env | nn | update | train | all")
      ->required()
      ->check(CLI::IsMember({"env", "nn", "update", "train", "all"}));
  app.add_option("--json", json_path, "write the results as one JSON object to this file");
  app.add_option("--repeats", options.repeats, "timed repeats (median reported)")->check(CLI::Range(1, 1000));
  app.add_flag("--quick", options.quick, "small workloads (smoke test)");
  CLI11_PARSE(app, argc, argv);
  try {
    nlohmann::json out = nlohmann::json::object();
    auto merge = [&](const nlohmann::json& part) {
      for (const auto& item : part.items()) out[item.key()] = item.value();
    };
    if (suite == "env" || suite == "all") merge(coopnav::bench::RunEnvBench(options));
    if (suite == "nn" || suite == "all") merge(coopnav::bench::RunNnBench(options));
    if (suite == "update" || suite == "all") merge(coopnav::bench::RunUpdateBench(options));
    // A training run per shape, about a minute each: only when asked for, not in "all".
    if (suite == "train") merge(coopnav::bench::RunTrainBench(options));
    std::cout << out.dump(2) << std::endl;
    if (!json_path.empty()) coopnav::WriteFileAtomic(json_path, out.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "coopnav-bench: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
