#include "train/algorithms.hpp"

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/trainer.hpp"
#include "train/checkpoint.hpp"
#include "train/config_json.hpp"

namespace coopnav::detail {
namespace fs = std::filesystem;

namespace {

// A learned policy that owns its learner (LearnedPolicy, MappoPolicy), deterministic (tanh(mu)).
template <typename Learner, typename LearnerPolicy>
class OwningPolicy final : public Policy {
 public:
  OwningPolicy(std::unique_ptr<Learner> learner, std::string name)
      : learner_(std::move(learner)), policy_(learner_.get(), /*deterministic=*/true, std::move(name)) {}
  std::string name() const override { return policy_.name(); }
  void Reset(int num_agents) override { policy_.Reset(num_agents); }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override { policy_.Act(obs, rng, actions); }
  const Eigen::MatrixXd* gate_weights() const override { return policy_.gate_weights(); }

 private:
  std::unique_ptr<Learner> learner_;
  LearnerPolicy policy_;
};

// The progress line of either trainer's episode log; MASAC's stage is the curriculum stage being
// learned, MAPPO's the scenario flown.
const std::string& StageOf(const EpisodeLog& l) { return l.stage; }
const std::string& StageOf(const MappoEpisodeLog& l) { return l.scenario; }
void CopyCurriculum(const TrainSummary& s, TrainRunSummary* out) {
  out->finished_curriculum = s.finished_curriculum;
  out->mastered = s.mastered;
}
void CopyCurriculum(const MappoTrainSummary& /*no curriculum*/, TrainRunSummary* /*out*/) {}

// One run of `TrainerType` from its parsed config, as TrainFromConfig promises.
template <typename TrainerType, typename Config>
TrainRunSummary TrainWith(const char* name, const JsonView& view, const std::string& run_dir,
                          const TrainRunOptions& options, const std::atomic<bool>* stop,
                          const std::function<void(const TrainProgress&)>& on_progress) {
  Config config;
  ReadTrainConfig(view, &config);
  CheckConfigScenarios(view, name, config.sim.uav.radius);
  if (options.seed >= 0 && !options.resume) config.seed = static_cast<std::uint64_t>(options.seed);
  if (options.episodes > 0) config.episodes = options.episodes;
  TrainerType trainer(config, run_dir);
  if (options.resume) trainer.Resume();
  const int first_episode = trainer.episode();
  const long first_steps = trainer.env_steps();
  const auto s = trainer.Run(config.episodes, stop, [&](const auto& l) {
    if (!on_progress) return;
    TrainProgress p;
    p.episode = l.episode;
    p.budget = config.episodes;
    p.first_episode = first_episode;
    p.stage = StageOf(l);
    p.recent_eta = l.recent_eta;
    p.recent_xi = l.recent_xi;
    p.team_return = l.team_return;
    p.env_steps = l.env_steps;
    p.first_env_steps = first_steps;
    p.updates = l.updates;
    p.seconds = l.seconds;
    on_progress(p);
  });
  TrainRunSummary out;
  out.algorithm = name;
  out.episodes = s.episodes;
  out.env_steps = s.env_steps;
  out.updates = s.updates;
  out.interrupted = s.interrupted;
  out.seconds = s.seconds;
  CopyCurriculum(s, &out);
  return out;
}

TrainRunSummary TrainMasac(const JsonView& view, const std::string& run_dir, const TrainRunOptions& options,
                           const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress) {
  return TrainWith<Trainer, TrainConfig>("masac", view, run_dir, options, stop, on_progress);
}

TrainRunSummary TrainMappo(const JsonView& view, const std::string& run_dir, const TrainRunOptions& options,
                           const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress) {
  return TrainWith<MappoTrainer, MappoTrainConfig>("mappo", view, run_dir, options, stop, on_progress);
}

TrainedTeam LoadMasac(const std::string& path, const std::string& label) {
  TrainConfig config;
  auto learner = LoadTrainedLearner(path, &config);
  return {std::make_unique<OwningPolicy<MasacLearner, LearnedPolicy>>(std::move(learner), label), config.sim,
          config.task, config.eval.intervention};
}

TrainedTeam LoadMappo(const std::string& path, const std::string& /*label: always "mappo"*/) {
  MappoTrainConfig config;
  auto learner = LoadMappoRun(path, &config);
  return {std::make_unique<OwningPolicy<MappoLearner, MappoPolicy>>(std::move(learner), "mappo"), config.sim,
          config.task, config.eval.intervention};
}

const Algorithm kAlgorithms[] = {
    {"masac", "curriculum", "stages", [] { return CurriculumConfig{}.stages.front(); }, /*variety=*/true, TrainMasac,
     LoadMasac},
    {"mappo", nullptr, "scenarios", [] { return MappoTrainConfig{}.scenarios.front(); }, /*variety=*/false, TrainMappo,
     LoadMappo},
};

}  // namespace

const Algorithm& FindAlgorithm(const std::string& name) {
  for (const Algorithm& a : kAlgorithms)
    if (name == a.name) return a;
  COOPNAV_THROW("unknown training algorithm '" << name << "' (expected masac or mappo)");
}

const Algorithm& AlgorithmOfRun(const std::string& path) {
  const std::string dir = fs::is_directory(path) ? path : fs::path(path).parent_path().string();
  const std::string config_path = RunDirectory(dir.empty() ? std::string(".") : dir).config();
  if (!fs::exists(config_path)) return kAlgorithms[0];
  return FindAlgorithm(TrainConfigAlgorithm(ReadFile(config_path), config_path));
}

}  // namespace coopnav::detail
