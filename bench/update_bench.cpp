// `coopnav-bench update`: one full MASAC update (critic, both actors with BC, temperatures,
// Polyak) at the paper's shapes: 2 agents, batch 128, K 16, hidden 128, 4 experts, 128 coop +
// 128 individual BC samples per agent. Median wall-clock ms over repeats, with the actor
// work on 1 thread and on one thread per agent.
#include "bench/bench.hpp"
#include "coopnav/nn/isa.hpp"
#include "coopnav/rl/masac.hpp"

namespace coopnav::bench {
namespace {

void FillUniform(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo, double hi, RlMatrix* m) {
  m->resize(rows, cols);
  for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = static_cast<float>(rng.Uniform(lo, hi));
}

double MedianUpdateMs(int threads, const BenchOptions& options) {
  const int n = 2, b = 128, k = 16, m = 128;
  MasacConfig config;
  config.threads = threads;
  Rng rng(2024);
  MasacLearner learner(config, n, rng);
  Rng data(7);
  ReplayBatch batch;
  BcBatch bc;
  bc.beta = 0.2f;
  for (int i = 0; i < n; ++i) {
    batch.windows.emplace_back();
    batch.next_windows.emplace_back();
    FillUniform(data, b * k, 33, 0, 1, &batch.windows.back());
    FillUniform(data, b * k, 33, 0, 1, &batch.next_windows.back());
    bc.windows.emplace_back();
    bc.actions.emplace_back();
    FillUniform(data, 2 * m * k, 33, 0, 1, &bc.windows.back());
    FillUniform(data, 2 * m, 3, -1, 1, &bc.actions.back());
    RlMatrix w(2 * m, 1);
    w.topRows(m).setConstant(1.0f / m);
    w.bottomRows(m).setConstant((1.0f / 3.0f) / m);
    bc.weights.push_back(w);
  }
  FillUniform(data, b, n * 33, 0, 1, &batch.state);
  FillUniform(data, b, n * 33, 0, 1, &batch.next_state);
  FillUniform(data, b, n * 3, -1, 1, &batch.actions);
  FillUniform(data, b, 1, -1, 1, &batch.reward);
  batch.done = RlMatrix::Zero(b, 1);
  batch.scenario_id.assign(b, 0);
  batch.pair_id.assign(b, 0);
  learner.Update(batch, &bc);  // warm-up: tapes and workspaces reach their steady size
  std::vector<double> ms;
  const int repeats = options.quick ? 1 : std::max(1, options.repeats);
  for (int r = 0; r < repeats; ++r) ms.push_back(1e3 * TimeSeconds([&] { learner.Update(batch, &bc); }));
  return Median(ms);
}

}  // namespace

nlohmann::json RunUpdateBench(const BenchOptions& options) {
  const double one = MedianUpdateMs(1, options);
  const double two = MedianUpdateMs(2, options);
  nlohmann::json j;
  j["update"] = {{"masac_update_ms", two},
                 {"threads", 2},
                 {"masac_update_ms_1thread", one},
                 {"agents", 2},
                 {"batch", 128},
                 {"window", 16},
                 {"hidden", 128},
                 {"experts", 4},
                 {"bc_samples_per_agent", 256},
                 {"isa", nn::KernelIsa()}};
  return j;
}

}  // namespace coopnav::bench
