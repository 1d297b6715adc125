// The escape strategies of the override: what heading a running override flies. TeamIntervention
// builds its list once from the config (the planned escape first when configured, the scored
// escape of S8 always last, as the fallback) and asks each in turn until one has a heading.
// docs/intervention.md, "Escape strategies".
#pragma once

#include <Eigen/Core>

namespace coopnav {

struct WorldState;  // env/world.hpp
class VisitMemory;  // obs/memory.hpp

// The heading an override flies, per agent.
struct EscapeHeading {
  double angle = 0.0;     // rad from +x, CCW
  bool dead_end = false;  // the scored escape last chose it in dead-end mode (this step)
};

// What a strategy sees of agent `agent` at a step.
struct EscapeContext {
  int agent;
  const WorldState& state;
  const VisitMemory& memory;
  const Eigen::Vector2d& recent_motion;  // m/step, decayed mean horizontal displacement
};

class EscapeStrategy {
 public:
  virtual ~EscapeStrategy() = default;
  // A new scenario: per-agent buffers over the horizontal bounds.
  virtual void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) = 0;
  // An episode's start (every agent, arrived or not).
  virtual void Reset(const WorldState& state) = 0;
  // After each simulator step, before the diagnosis (the scans of the agents still flying).
  virtual void Observe(const WorldState& /*state*/) {}
  // On a trigger: the heading to fly; false when this strategy has none (the next is asked).
  virtual bool Start(const EscapeContext& context, EscapeHeading* heading) = 0;
  // At each overridden step: the heading to fly now (starting from the current one); false
  // when this strategy has none.
  virtual bool Follow(const EscapeContext& context, EscapeHeading* heading) = 0;
};

}  // namespace coopnav
