// Steady state does not touch the heap: after a warm-up step, a training step (forward, backward,
// Adam) and an inference call with unchanged shapes allocate nothing.
//
// The heap is observed by interposing malloc/calloc/realloc for this test program (glibc's own
// entry points do the work). Eigen allocates through malloc and operator new goes there too, so
// every allocation is seen. The counter is the only global in the nn tests; it exists because
// the heap itself is global.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstddef>

#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/optim.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn

// Sanitizers bring their own malloc; the interposition (and the test) is only for normal builds.
// GCC defines __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__; clang 14 only answers __has_feature.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define COOPNAV_NN_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define COOPNAV_NN_COUNT_MALLOC 0
#endif
#endif
#ifndef COOPNAV_NN_COUNT_MALLOC
#define COOPNAV_NN_COUNT_MALLOC 1
#endif

#if COOPNAV_NN_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

extern "C" void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
#else
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
#endif

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::RandomMatrix;

TEST_CASE("Training steps and inference do not allocate in steady state", "[nn][perf]") {
  if (!COOPNAV_NN_COUNT_MALLOC) {
    WARN("allocation counting is off under sanitizers");
    return;
  }
  Rng rng(51);
  for (const bool moe : {true, false}) {
    MoeActorConfig config;
    config.use_moe = moe;
    MoeActor actor(config, rng);
    AdamConfig adam_config;
    adam_config.max_grad_norm = 1.0f;
    Adam adam(actor.NamedParameters(), adam_config);
    const Index batch = 8;
    const Matrix window = RandomMatrix(rng, batch * config.window, config.obs_dim);
    const Matrix omega = RandomMatrix(rng, batch, config.omega_dim);
    const Matrix eps = RandomMatrix(rng, batch, config.action_dim);
    Tape tape;
    auto step = [&] {
      tape.Reset();
      const ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
      const Var u = GaussianSample(out.mu, out.log_sigma, eps);
      const Var a = Tanh(u);
      const Var loss = Mean(Square(a)) + Mean(SumFeatures(Softplus(-2.0f * u)));
      adam.ZeroGrad();
      tape.Backward(loss);
      adam.Step();
    };
    ActorWorkspace ws;
    const Matrix one_window = window.topRows(config.window);
    const Matrix one_omega = omega.topRows(1);
    step();
    step();
    actor.Infer(one_window, one_omega, &ws);
    const long before = g_allocations.load();
    step();
    step();
    const long after_steps = g_allocations.load();
    actor.Infer(one_window, one_omega, &ws);
    const long after_infer = g_allocations.load();
    INFO("use_moe " << moe);
    CHECK(after_steps - before == 0);
    CHECK(after_infer - after_steps == 0);
  }
}
