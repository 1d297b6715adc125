#include "coopnav/train/progress.hpp"

#include <sstream>

#include "coopnav/core/error.hpp"
#include "train/run_directory.hpp"

namespace coopnav {

double TrainEpisodeLog::Column(const std::string& name) const {
  std::string names;
  for (const LearnerColumn& c : learner) {
    if (name == c.name) return c.value;
    names += names.empty() ? c.name : std::string(", ") + c.name;
  }
  COOPNAV_THROW("episode log: no column '" << name << "' (this algorithm logs " << names << ")");
}

namespace detail {

std::string EpisodesCsvHeader(const std::vector<LearnerColumn>& columns) {
  std::string header =
      "episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,recent_eta,recent_xi,"
      "env_steps,updates";
  for (const LearnerColumn& c : columns) header += std::string(",") + c.name;
  return header + ",seconds";
}

std::string EpisodesCsvRow(const TrainEpisodeLog& l) {
  std::ostringstream out;
  out << l.episode << "," << l.stage << "," << l.scenario << "," << l.variant << "," << l.steps << "," << l.team_return
      << "," << l.all_arrived << "," << l.collisions << "," << l.intervention_rate << "," << l.recent_eta << ","
      << l.recent_xi << "," << l.env_steps << "," << l.updates;
  for (const LearnerColumn& c : l.learner) {
    out << ",";
    if (c.integer) {
      out << static_cast<long long>(c.value);
    } else {
      out << c.value;
    }
  }
  out << "," << l.seconds << "\n";
  return out.str();
}

Json EndEventJson(const TrainRunSummary& s) {
  Json j = {{"event", "end"},           {"episode", s.episodes},        {"env_steps", s.env_steps},
            {"updates", s.updates},     {"interrupted", s.interrupted}, {"seconds", s.seconds}};
  if (s.curriculum) {
    j["finished_curriculum"] = s.finished_curriculum;
    j["mastered"] = s.mastered;
  }
  return j;
}

}  // namespace detail
}  // namespace coopnav
