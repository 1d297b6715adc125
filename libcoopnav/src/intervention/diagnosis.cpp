#include "coopnav/intervention/diagnosis.hpp"

#include "coopnav/core/error.hpp"

namespace coopnav {

LocalOptimaFlags DiagnoseLocalOptima(const WindowSummary& w, const DiagnosisConfig& c, double rho_target) {
  LocalOptimaFlags f;
  if (!w.full) return f;
  f.hover = w.span < c.hover_span;
  f.repeat = w.unique_ratio < rho_target;
  f.block = w.distance < c.block_distance && w.mean_progress < c.min_progress && w.mean_goal_reading < c.block_reading;
  f.wander = w.distance > c.wander_distance && w.mean_progress < c.min_progress && w.span > c.wander_span;
  f.stall = c.stall && w.mean_progress < c.min_progress;
  return f;
}

bool TriggerAllowed(double distance, double r_goal, const DiagnosisConfig& c) {
  return distance > r_goal + c.goal_margin;
}

DiagnosisMonitor::DiagnosisMonitor(const DiagnosisConfig& config, int window) : config_(config), window_(window) {
  COOPNAV_THROW_UNLESS(window >= 2, "intervention: window must be >= 2 steps, got " << window);
  distances_.reserve(window + 1);
  readings_.reserve(window + 1);
}

void DiagnosisMonitor::Reset() {
  distances_.clear();
  readings_.clear();
  flags_ = LocalOptimaFlags{};
  summary_ = WindowSummary{};
}

const LocalOptimaFlags& DiagnosisMonitor::Update(double distance, double goal_reading, const VisitMemory& memory) {
  if (static_cast<int>(distances_.size()) >= window_) {
    distances_.erase(distances_.begin());
    readings_.erase(readings_.begin());
  }
  distances_.push_back(distance);
  readings_.push_back(goal_reading);
  const int n = static_cast<int>(distances_.size());
  summary_.full = n >= window_ && memory.window_size() >= window_;
  summary_.span = memory.Span();
  summary_.unique_ratio = memory.UniqueRatio();
  summary_.mean_progress = n > 1 ? (distances_.front() - distances_.back()) / (n - 1) : 0.0;
  double sum = 0.0;
  for (double r : readings_) sum += r;
  summary_.mean_goal_reading = sum / n;
  summary_.distance = distance;
  flags_ = DiagnoseLocalOptima(summary_, config_, memory.config().rho_target);
  return flags_;
}

}  // namespace coopnav
