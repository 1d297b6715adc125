#include "train/algorithms.hpp"

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/trainer.hpp"
#include "train/run_directory.hpp"
#include "train/config_json.hpp"

namespace coopnav::detail {
namespace fs = std::filesystem;

namespace {

// A trained team of one algorithm: its learner and the two policies over it.
template <typename Learner, typename LearnerPolicy>
class LearnerTeam final : public TrainedTeam {
 public:
  LearnerTeam(const char* algorithm, std::unique_ptr<Learner> learner, const std::string& label, SimConfig sim,
              TaskConfig task, bool default_intervention)
      : TrainedTeam(algorithm, std::move(sim), std::move(task), default_intervention),
        learner_(std::move(learner)),
        deterministic_(learner_.get(), /*deterministic=*/true, label),
        sampling_(learner_.get(), /*deterministic=*/false, label) {}
  Policy& policy(bool deterministic) override {
    if (deterministic) return deterministic_;
    return sampling_;
  }
  int num_agents() const override { return learner_->num_agents(); }

 private:
  std::unique_ptr<Learner> learner_;
  LearnerPolicy deterministic_, sampling_;
};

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
  const int first_episode = trainer.counters().episode;
  const long first_steps = trainer.counters().env_steps;
  return trainer.Run(config.episodes, stop, [&](const TrainEpisodeLog& l) {
    if (on_progress) on_progress(TrainProgress{l, config.episodes, first_episode, first_steps});
  });
}

TrainRunSummary TrainMasac(const JsonView& view, const std::string& run_dir, const TrainRunOptions& options,
                           const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress) {
  return TrainWith<Trainer, TrainConfig>("masac", view, run_dir, options, stop, on_progress);
}

TrainRunSummary TrainMappo(const JsonView& view, const std::string& run_dir, const TrainRunOptions& options,
                           const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress) {
  return TrainWith<MappoTrainer, MappoTrainConfig>("mappo", view, run_dir, options, stop, on_progress);
}

std::unique_ptr<TrainedTeam> LoadMasac(const std::string& path, const std::string& label) {
  TrainConfig config;
  auto learner = LoadTrainedLearner(path, &config);
  return std::make_unique<LearnerTeam<MasacLearner, LearnedPolicy>>("masac", std::move(learner), label, config.sim,
                                                                     config.task, config.eval.intervention);
}

std::unique_ptr<TrainedTeam> LoadMappo(const std::string& path, const std::string& /*label: always "mappo"*/) {
  MappoTrainConfig config;
  auto learner = LoadMappoRun(path, &config);
  return std::make_unique<LearnerTeam<MappoLearner, MappoPolicy>>("mappo", std::move(learner), "mappo", config.sim,
                                                                   config.task, config.eval.intervention);
}

template <typename Config>
void CheckConfig(const JsonView& view) {
  Config config;
  ReadTrainConfig(view, &config);
}

}  // namespace

const std::vector<Algorithm>& Algorithms() {
  static const std::vector<Algorithm> algorithms = {
      {"masac", "curriculum", "stages", [] { return CurriculumConfig{}.stages.front(); }, /*variety=*/true,
       CheckConfig<TrainConfig>, TrainMasac, LoadMasac},
      {"mappo", nullptr, "scenarios", [] { return MappoTrainConfig{}.scenarios.front(); }, /*variety=*/false,
       CheckConfig<MappoTrainConfig>, TrainMappo, LoadMappo},
  };
  return algorithms;
}

namespace {
// "masac or mappo", quoted or not.
std::string AlgorithmNames(const char* quote) {
  std::string names;
  for (const Algorithm& a : Algorithms())
    names += (names.empty() ? "" : " or ") + std::string(quote) + a.name + quote;
  return names;
}
}  // namespace

const Algorithm& FindAlgorithm(const std::string& name) {
  for (const Algorithm& a : Algorithms())
    if (name == a.name) return a;
  COOPNAV_THROW("unknown training algorithm '" << name << "' (expected " << AlgorithmNames("") << ")");
}

const Algorithm& AlgorithmOfConfig(const JsonView& view) {
  view.ExpectObject();
  if (!view.Has("algorithm")) return Algorithms().front();
  const std::string name = view["algorithm"].String();
  for (const Algorithm& a : Algorithms())
    if (name == a.name) return a;
  view["algorithm"].Fail("expected " + AlgorithmNames("\"") + ", got \"" + name + "\"");
}

const Algorithm& AlgorithmOfRun(const std::string& path) {
  const std::string dir = fs::is_directory(path) ? path : fs::path(path).parent_path().string();
  const std::string config_path = RunDirectory(dir.empty() ? std::string(".") : dir).config();
  if (!fs::exists(config_path)) return Algorithms().front();
  const Json root = ParseJsonStrict(ReadFile(config_path), config_path);
  return AlgorithmOfConfig(JsonView(root, config_path));
}

}  // namespace coopnav::detail

namespace coopnav {

std::string TrainConfigAlgorithm(const std::string& json_text, const std::string& source) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  return detail::AlgorithmOfConfig(detail::JsonView(root, source)).name;
}

}  // namespace coopnav
