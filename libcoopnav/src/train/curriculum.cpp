#include "coopnav/train/curriculum.hpp"

#include <algorithm>

#include "coopnav/core/error.hpp"

namespace coopnav {

Curriculum::Curriculum(CurriculumConfig config, std::vector<StageThresholds> thresholds)
    : config_(std::move(config)), thresholds_(std::move(thresholds)) {
  COOPNAV_THROW_UNLESS(!config_.stages.empty(), "curriculum.stages: expected at least one stage");
  COOPNAV_THROW_UNLESS(thresholds_.size() == config_.stages.size(),
                       "curriculum: " << thresholds_.size() << " thresholds for " << config_.stages.size() << " stages");
  COOPNAV_THROW_UNLESS(config_.p_hist >= 0 && config_.p_hist <= 1, "curriculum.p_hist: expected [0, 1], got " << config_.p_hist);
  COOPNAV_THROW_UNLESS(config_.eval_interval >= 1, "curriculum.eval_interval: expected >= 1, got " << config_.eval_interval);
  COOPNAV_THROW_UNLESS(config_.eval_episodes >= 1, "curriculum.eval_episodes: expected >= 1, got " << config_.eval_episodes);
  COOPNAV_THROW_UNLESS(config_.prefill_episodes >= 0, "curriculum.prefill_episodes: expected >= 0");
  for (int s = 0; s < num_stages(); ++s) queue_.push_back(s);
}

bool Curriculum::Passes(int stage, const StageEvaluation& e) const {
  const StageThresholds& t = thresholds_.at(static_cast<std::size_t>(stage));
  return e.eta >= t.tau_eta && (!config_.safety_condition || e.xi <= t.tau_xi);
}

int Curriculum::NextEpisodeStage(Rng& rng) const {
  const int current = current_stage();
  if (mastered_.empty()) return current;
  if (current < 0 || rng.Uniform() < config_.p_hist) {
    return mastered_[rng.UniformInt(mastered_.size())];
  }
  return current;
}

void Curriculum::Recheck(const Evaluate& evaluate, CurriculumEvent* event) const {
  for (int s : mastered_) {
    const StageEvaluation r = evaluate(s);
    event->retrospective.push_back(s);
    event->retrospective_results.push_back(r);
    if (!Passes(s, r)) event->reinstated.push_back(s);
  }
}

void Curriculum::Reinstate(int stage) {
  mastered_.erase(std::remove(mastered_.begin(), mastered_.end(), stage), mastered_.end());
  if (config_.reinstate == CurriculumConfig::Reinstate::kEnd) {
    queue_.push_back(stage);
  } else {
    queue_.insert(std::upper_bound(queue_.begin(), queue_.end(), stage), stage);
  }
}

CurriculumEvent Curriculum::OnEvaluation(const StageEvaluation& current, const Evaluate& evaluate) {
  COOPNAV_THROW_UNLESS(!finished(), "Curriculum::OnEvaluation: every stage is already mastered");
  CurriculumEvent event;
  event.stage = current_stage();
  event.result = current;
  event.passed = Passes(event.stage, current);
  if (event.passed) {
    if (config_.retrospective) Recheck(evaluate, &event);
    queue_.erase(queue_.begin());
    mastered_.push_back(event.stage);
    for (int s : event.reinstated) Reinstate(s);
    event.prefill = mastered_;
    if (config_.prefill_episodes == 0) event.prefill.clear();
  }
  event.next_stage = current_stage();
  return event;
}

CurriculumEvent Curriculum::StartupEvaluation(const Evaluate& evaluate) {
  CurriculumEvent event;
  Recheck(evaluate, &event);
  for (int s : event.reinstated) Reinstate(s);
  event.prefill = config_.prefill_episodes > 0 ? mastered_ : std::vector<int>{};
  event.next_stage = current_stage();
  return event;
}

void Curriculum::Restore(const std::vector<int>& mastered, const std::vector<int>& queue) {
  std::vector<int> all = mastered;
  all.insert(all.end(), queue.begin(), queue.end());
  std::sort(all.begin(), all.end());
  std::vector<int> expected(static_cast<std::size_t>(num_stages()));
  for (int s = 0; s < num_stages(); ++s) expected[s] = s;
  COOPNAV_THROW_UNLESS(all == expected, "curriculum state: mastered and queued stages must partition 0.." << num_stages() - 1);
  COOPNAV_THROW_UNLESS(config_.reinstate == CurriculumConfig::Reinstate::kEnd || std::is_sorted(queue.begin(), queue.end()),
                       "curriculum state: the queue must be in curriculum order (curriculum.reinstate \"in_order\")");
  mastered_ = mastered;
  queue_ = queue;
}

}  // namespace coopnav
