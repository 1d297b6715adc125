// Step must not allocate (S2 / issue: "No allocation inside Step"). This program counts every
// global operator new; the test steps a warmed-up world and checks the count does not move.
#include <catch2/catch.hpp>

// Sanitizers interpose their own allocator; replacing operator new beside it trips ASan's
// alloc-dealloc checks in every test of this program, so the count runs in normal builds only.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define COOPNAV_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define COOPNAV_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef COOPNAV_COUNT_ALLOCATIONS
#define COOPNAV_COUNT_ALLOCATIONS 1
#endif

#if COOPNAV_COUNT_ALLOCATIONS

#include <atomic>
#include <cstdlib>
#include <new>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/world.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("WorldModel::Step does not allocate", "[env][world][allocation]") {
  for (const std::string name : {"maze_05", "maze_07"}) {
    const coopnav::WorldModel model(coopnav::LoadScenario(name), coopnav::SimConfig{});
    coopnav::WorldState state = model.MakeState();
    model.Reset(1, 0, &state);
    coopnav::Rng rng(2);
    Eigen::MatrixX3d actions(model.num_agents(), 3);
    auto fill = [&] {
      for (int i = 0; i < actions.rows(); ++i)
        for (int c = 0; c < 3; ++c) actions(i, c) = rng.Uniform(-1, 1);
    };
    // Warm-up: FCL's per-thread scratch results grow on the first hits.
    for (int k = 0; k < 200; ++k) {
      fill();
      model.Step(actions, &state);
    }
    const long before = g_allocations.load();
    int steps = 0, dynamic_hits = 0;
    while (!state.done && steps < 250) {
      fill();
      model.Step(actions, &state);
      for (int i = 0; i < model.num_agents(); ++i) dynamic_hits += state.collided[i][2];
      ++steps;
    }
    const long allocations = g_allocations.load() - before;  // read before INFO allocates
    INFO(name << ": " << steps << " steps, " << dynamic_hits << " dynamic contacts");
    CHECK(allocations == 0);
  }
}

#endif  // COOPNAV_COUNT_ALLOCATIONS
