// The training log's "recent eta / xi": outcomes of the last `capacity` training episodes.
// Shared by the MASAC and MAPPO trainers.
#pragma once

#include <deque>
#include <utility>

namespace coopnav::detail {

// Pushes (all arrived, any collision) and trims to `capacity`; fills *eta and *xi with the
// fractions over the window.
inline void PushRecentOutcome(std::deque<std::pair<bool, bool>>* window, int capacity, bool arrived, bool collided,
                              double* eta, double* xi) {
  window->emplace_back(arrived, collided);
  while (static_cast<int>(window->size()) > capacity) window->pop_front();
  *eta = *xi = 0.0;
  for (const auto& [a, c] : *window) {
    *eta += a;
    *xi += c;
  }
  *eta /= window->size();
  *xi /= window->size();
}

}  // namespace coopnav::detail
