// coopnav-bench nn: the MoE actor at the paper's shapes (batch 128, K 16, hidden 128, 4 experts).
//   actor_fwd_bwd_ms   one training step: forward, a SAC-style loss, backward, Adam
//   actor_infer_us     one single-sample forward without a tape (acting)
//   gflops             GEMM FLOPs of the step's forward and backward / step time
//   gemm_peak_gflops   the float GEMM rate of the kernels the step runs on (nn/isa.hpp), measured
//                      in the same run
//   isa                those kernels: x86-64-v3 (portable) or x86-64-v4 (AVX-512)
// Single thread (Eigen without OpenMP). bench/torch_peer.py times the same step in PyTorch.
// First, before Eigen: the same GEMM configuration as the nn sources (the GEMM templates are
// instantiated here too, and one definition must serve both).
#include "nn/eigen_config.hpp"

#include <Eigen/Core>
#include <cmath>

#include "bench/bench.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/nn/isa.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/optim.hpp"
#include "nn/isa.hpp"  // libcoopnav/src: the kernels' GEMM, timed alone

namespace coopnav::bench {
namespace {

using nn::Index;
using nn::Matrix;

Matrix RandomMatrix(Rng& rng, Index rows, Index cols) {
  Matrix m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1.0, 1.0));
  return m;
}

// GEMM FLOPs (2 m n k per product) of one forward and backward of the actor, counting only
// the products the backward actually runs (no gradient for the observation input).
double ActorStepFlops(const nn::MoeActorConfig& c, Index batch) {
  const double b = static_cast<double>(batch), k = static_cast<double>(c.window), h = static_cast<double>(c.hidden);
  const double d = static_cast<double>(c.obs_dim), w = static_cast<double>(c.omega_dim);
  const double e = static_cast<double>(c.use_moe ? c.num_experts : 1), a = static_cast<double>(c.action_dim);
  double f = 0.0;
  f += 2 * (2 * b * k * d * h);                  // proj: forward, dW
  f += 3 * (2 * b * k * h * 4 * h);              // LSTM input projection: forward, dW_ih, dx
  f += 2 * (2 * b * (k - 1) * h * 4 * h);        // recurrence: forward and dh, steps 1..K-1
  f += 2 * b * k * h * 4 * h;                    // dW_hh over all steps
  f += 3 * (2 * b * h * h);                      // fc
  if (c.use_moe) f += 2 * (2 * b * w * h) + 3 * (2 * b * h * e);  // gate MLP
  f += e * 2 * 3 * (2 * b * h * a);              // mu and log_sigma heads
  return f;
}

// Sustained rate of C = A B^T (the layout the layers use) for an (m x k) * (k x n) product, on
// the GEMM kernel of this process.
double GemmGflops(Index m, Index n, Index k, const BenchOptions& options) {
  Rng rng(7);
  const Matrix a = RandomMatrix(rng, m, k);
  const Matrix b = RandomMatrix(rng, n, k);
  Matrix c(m, n);
  const double flops = 2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k);
  const int inner = std::max(1, static_cast<int>((options.quick ? 2e8 : 2e9) / flops));
  const nn::detail::KernelTable& kernels = nn::detail::Kernels();
  auto product = [&] { kernels.gemm(nn::detail::GemmOp::kNT, m, n, k, a.data(), k, b.data(), k, c.data(), n, false); };
  product();  // warm-up
  std::vector<double> rates;
  for (int r = 0; r < options.repeats; ++r) {
    const double s = TimeSeconds([&] {
      for (int i = 0; i < inner; ++i) product();
    });
    rates.push_back(flops * inner / s * 1e-9);
  }
  return Median(rates);
}

}  // namespace

nlohmann::json RunNnBench(const BenchOptions& options) {
  nn::MoeActorConfig config;  // the paper's shapes (SPEC S9)
  const Index batch = options.quick ? 16 : 128;
  Rng rng(2024);
  nn::MoeActor actor(config, rng);
  nn::AdamConfig adam_config;
  adam_config.learning_rate = 5e-5f;
  nn::Adam adam(actor.NamedParameters(), adam_config);
  const Matrix window = RandomMatrix(rng, batch * config.window, config.obs_dim);
  const Matrix omega = RandomMatrix(rng, batch, config.omega_dim);
  Matrix eps(batch, config.action_dim);
  for (Index i = 0; i < eps.size(); ++i) eps.data()[i] = static_cast<float>(rng.Normal());

  nn::Tape tape;
  // The step torch_peer.py mirrors: u = mu + sigma eps, loss = mean_b sum_a tanh(u)^2 - mean_b sum_a log_sigma.
  auto step = [&] {
    tape.Reset();
    const nn::ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
    const nn::Var u = nn::GaussianSample(out.mu, out.log_sigma, eps);
    const nn::Var loss =
        nn::Mean(nn::SumFeatures(nn::Square(nn::Tanh(u)))) - nn::Mean(nn::SumFeatures(out.log_sigma));
    adam.ZeroGrad();
    tape.Backward(loss);
    adam.Step();
  };
  for (int i = 0; i < 3; ++i) step();
  const int steps_per_repeat = options.quick ? 2 : 10;
  std::vector<double> step_ms;
  for (int r = 0; r < options.repeats; ++r) {
    step_ms.push_back(1e3 * TimeSeconds([&] {
                        for (int i = 0; i < steps_per_repeat; ++i) step();
                      }) / steps_per_repeat);
  }

  nn::ActorWorkspace ws;
  const Matrix one_window = window.topRows(config.window);
  const Matrix one_omega = omega.topRows(1);
  for (int i = 0; i < 20; ++i) actor.Infer(one_window, one_omega, &ws);
  const int calls = options.quick ? 20 : 500;
  std::vector<double> infer_us;
  for (int r = 0; r < options.repeats; ++r) {
    infer_us.push_back(1e6 * TimeSeconds([&] {
                         for (int i = 0; i < calls; ++i) {
                           actor.Infer(one_window, one_omega, &ws);
                         }
                       }) / calls);
  }

  const double fwd_bwd_ms = Median(step_ms);
  const double flops = ActorStepFlops(config, batch);
  // Eigen's rate at a large square product and at the actor's own dominant shape; the better
  // of the two is the reference the step is compared against.
  const double gemm_square = GemmGflops(512, 512, 512, options);
  const double gemm_actor = GemmGflops(batch * config.window, 4 * config.hidden, config.hidden, options);
  const double gemm_peak = std::max(gemm_square, gemm_actor);
  const double gflops = flops / (fwd_bwd_ms * 1e-3) * 1e-9;
  nlohmann::json nn_json = {
      {"actor_fwd_bwd_ms", fwd_bwd_ms},
      {"actor_infer_us", Median(infer_us)},
      {"gflops", gflops},
      {"gemm_peak_gflops", gemm_peak},
      {"gemm_fraction", gflops / gemm_peak},
      {"gemm_512_gflops", gemm_square},
      {"gemm_actor_shape_gflops", gemm_actor},
      {"flops_per_step", flops},
      {"batch", batch},
      {"window", config.window},
      {"hidden", config.hidden},
      {"experts", config.num_experts},
      {"threads", 1},
      {"repeats", options.repeats},
      {"isa", nn::KernelIsa()},
  };
  return {{"nn", nn_json}};
}

}  // namespace coopnav::bench
