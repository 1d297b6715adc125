// coopnav._coopnav: the pybind11 binding of libcoopnav behind the Python package (docs/python.md).
// Array marshalling only, over the library's public headers: a batch of NavEnvs stepped from
// numpy arrays (their configs read by ParseEnvConfig, their episodes ordered by EpisodeSchedule
// and recorded by EpisodeRecorder, their infos copied by StepInfoFields, their images drawn by
// RenderTopView), a trained team of either algorithm (TrainedTeam, evaluated by EvalTeam as
// coopnav-eval does) and the evaluation's records and report. The PettingZoo-style dicts, the
// spaces and the seeding rules live in python/coopnav/__init__.py.
//
// Arrays cross the boundary once: every step writes the NavEnvs' results straight into freshly
// allocated numpy arrays (observations float32, rewards float64, flags bool), with the GIL
// released while C++ steps. Every coopnav::Error becomes coopnav.Error (a ValueError) with the
// library's message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/core/version.hpp"
#include "coopnav/env/render.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/run.hpp"

namespace py = pybind11;

namespace coopnav {
namespace {

using FloatArray = py::array_t<float, py::array::c_style>;
using DoubleArray = py::array_t<double, py::array::c_style>;
using BoolArray = py::array_t<bool, py::array::c_style>;

// ---- array checks ---------------------------------------------------------------------------

std::string ShapeString(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

std::string ShapeString(const std::vector<py::ssize_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (std::size_t d = 0; d < shape.size(); ++d) s << (d ? ", " : "") << shape[d];
  s << (shape.size() == 1 ? ",)" : ")");
  return s.str();
}

// `value` as a float32 or float64 array of exactly `shape` (lists are converted; any other dtype,
// or another shape, throws naming `what`, the shape or dtype found and the one expected).
py::array FloatInput(const py::object& value, const std::vector<py::ssize_t>& shape, const std::string& what,
                     const std::string& layout) {
  const py::array a = py::array::ensure(value);
  COOPNAV_THROW_UNLESS(a, what << ": expected a numpy array of shape " << ShapeString(shape) << " " << layout
                                << ", got " << std::string(py::str(py::type::of(value).attr("__name__"))));
  const char kind = a.dtype().kind();
  const bool floating = kind == 'f' && (a.itemsize() == 4 || a.itemsize() == 8);
  COOPNAV_THROW_UNLESS(floating, what << ": dtype " << std::string(py::str(a.dtype()))
                                      << ", expected float32 or float64");
  bool same = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (py::ssize_t d = 0; same && d < a.ndim(); ++d) same = a.shape(d) == shape[static_cast<std::size_t>(d)];
  COOPNAV_THROW_UNLESS(same, what << ": shape " << ShapeString(a) << ", expected " << ShapeString(shape) << " "
                                  << layout);
  return a;
}

// Element `k` (row-major) of a float32/float64 array checked by FloatInput, as double.
double At(const py::array& a, const py::buffer_info& info, py::ssize_t k) {
  // FloatInput's arrays may be strided views; walk the strides.
  py::ssize_t offset = 0, rest = k;
  for (py::ssize_t d = a.ndim() - 1; d >= 0; --d) {
    offset += (rest % info.shape[d]) * info.strides[d];
    rest /= info.shape[d];
  }
  const char* p = static_cast<const char*>(info.ptr) + offset;
  if (info.itemsize == 4) {
    float v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  double v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// ---- one environment ------------------------------------------------------------------------

// One NavEnv on one scenario with its episode schedule (seed stream and pair-variant round robin),
// recording its episode as RunRollouts does (EpisodeRecorder), so the evaluation's metrics come
// from the same code.
class EnvSlot {
 public:
  EnvSlot(const std::string& scenario, const EnvConfig& config)
      : env_(config.sim, config.task),
        scenario_(env_.ScenarioIndex(scenario)),
        lengths_(ShortestPathLengths(env_.model(scenario_), config.sim)),
        schedule_(0, {num_variants()}) {}

  // seed set: the schedule restarts at it (as RunRollouts starts it for `coopnav-eval --seed`);
  // variant >= 0 flies that variant (the round robin continues after it).
  void Reset(std::optional<std::uint64_t> seed, int variant) {
    if (seed) schedule_.Restart(*seed);
    if (variant >= 0) {
      const int count = num_variants();
      COOPNAV_THROW_UNLESS(variant < count, "reset: variant " << variant << " is out of range [0, " << count << ") of "
                                                              << env_.model(scenario_).scenario().name);
      schedule_.Seek(variant);
    }
    // The schedule moves on only once the reset succeeded.
    EpisodeSchedule after = schedule_;
    const EpisodeSchedule::Episode next = after.Next();
    env_.Reset(next.seed, scenario_, next.variant);
    schedule_ = std::move(after);
    episode_seed_ = next.seed;
    recorder_.Begin(env_, next.seed, lengths_[static_cast<std::size_t>(next.variant)]);
    steps_ = 0;
    recorded_ = false;
  }

  const StepResult& Step(const Eigen::MatrixX3d& actions) {
    const StepResult& r = env_.Step(actions);
    recorder_.Record(env_, r);
    ++steps_;
    return r;
  }

  void Decide(const Eigen::MatrixXd* gates) { recorder_.Decide(gates); }

  // The finished episode's record (EpisodeRecorder::Finish), once per episode.
  const RolloutEpisode& Finish() {
    COOPNAV_THROW_UNLESS(env_.started() && env_.done(), "episode_record: the episode has not ended");
    if (!recorded_) recorder_.Finish(env_);
    recorded_ = true;
    return recorder_.episode();
  }

  NavEnv& env() { return env_; }
  const NavEnv& env() const { return env_; }
  int num_agents() const { return env_.model(scenario_).num_agents(); }
  int num_variants() const { return static_cast<int>(env_.model(scenario_).variants().size()); }
  const WorldModel& model() const { return env_.model(scenario_); }
  std::uint64_t episode_seed() const { return episode_seed_; }
  int steps() const { return steps_; }
  double episode_return() const { return recorder_.episode().team_return; }

 private:
  NavEnv env_;
  int scenario_ = 0;
  std::vector<std::vector<double>> lengths_;  // (variants, N) A* lengths for SPL
  EpisodeSchedule schedule_;
  std::uint64_t episode_seed_ = 0;
  int steps_ = 0;
  bool recorded_ = false;
  EpisodeRecorder recorder_;
};

// Runs f(e) for e in [0, n) on `threads` threads (contiguous blocks), rethrowing the first error.
template <typename F>
void ParallelFor(int n, int threads, F&& f) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int e = 0; e < n; ++e) f(e);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      try {
        for (int e = n * t / threads; e < n * (t + 1) / threads; ++e) f(e);
      } catch (...) {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    });
  }
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& err : errors)
    if (err) std::rethrow_exception(err);
}

// ---- the batch ------------------------------------------------------------------------------

// The output arrays of one reset or step, leading axis = environment.
struct StepArrays {
  FloatArray obs;             // (E, N, K, 33)
  DoubleArray reward;         // (E,) r_t
  DoubleArray team_reward;    // (E,) r_team
  DoubleArray agent_rewards;  // (E, N) r_i
  BoolArray terminated, truncated;  // (E, N)
  BoolArray done;             // (E,)
  // One per StepInfoFields() entry: (E, N[, width]) or, for a team field, (E[, width]); bool for
  // flags, float64 otherwise. `info_data` holds their buffers, written without the GIL.
  std::vector<py::array> info;
  std::vector<void*> info_data;
  BoolArray local_optima;     // (E, N, 5), see LocalOptimaFlagValues
};

// The diagnosis flags, by the library's field list (intervention/diagnosis.hpp).
constexpr int kNumLocalOptimaFlags = static_cast<int>(kLocalOptimaFlagFields.size());
void LocalOptimaFlagValues(const LocalOptimaFlags& f, bool* out) {
  for (int k = 0; k < kNumLocalOptimaFlags; ++k) out[k] = f.*kLocalOptimaFlagFields[k].member;
}

class BatchEnv {
 public:
  BatchEnv(const std::string& scenario, const std::string& config_json, int num_envs, int threads, bool autoreset)
      : threads_(threads), autoreset_(autoreset) {
    COOPNAV_THROW_UNLESS(num_envs >= 1 && num_envs <= 4096, "num_envs must be in [1, 4096], got " << num_envs);
    COOPNAV_THROW_UNLESS(threads >= 1 && threads <= 256, "threads must be in [1, 256], got " << threads);
    config_ = ParseEnvConfig(config_json, "config");
    slots_.reserve(static_cast<std::size_t>(num_envs));
    for (int e = 0; e < num_envs; ++e) slots_.push_back(std::make_unique<EnvSlot>(scenario, config_));
    actions_.assign(static_cast<std::size_t>(num_envs), Eigen::MatrixX3d::Zero(num_agents(), 3));
  }

  int num_envs() const { return static_cast<int>(slots_.size()); }
  int num_agents() const { return slots_.front()->num_agents(); }
  int window() const { return config_.task.obs.history; }
  // d_obs: the config's observation layout (33 for the paper's).
  const ObsLayout& obs_layout() const { return slots_.front()->env().obs_layout(); }
  int obs_dim() const { return obs_layout().dim(); }
  int num_variants() const { return slots_.front()->num_variants(); }
  std::string config_json() const { return EnvConfigToJson(config_); }
  const WorldModel& model() const { return slots_.front()->model(); }
  EnvSlot& slot(int e) {
    COOPNAV_THROW_UNLESS(e >= 0 && e < num_envs(), "environment index " << e << " out of range [0, " << num_envs() << ")");
    return *slots_[static_cast<std::size_t>(e)];
  }

  // seeds: one per environment (None: continue each stream); variants: one per environment
  // (None or -1: the round robin).
  py::dict Reset(const std::optional<std::vector<std::uint64_t>>& seeds, const std::optional<std::vector<int>>& variants) {
    const int n = num_envs();
    COOPNAV_THROW_UNLESS(!seeds || static_cast<int>(seeds->size()) == n,
                         "reset: " << seeds->size() << " seeds for " << n << " environments");
    COOPNAV_THROW_UNLESS(!variants || static_cast<int>(variants->size()) == n,
                         "reset: " << variants->size() << " variants for " << n << " environments");
    FloatArray obs(ObsShape());
    float* out = obs.mutable_data();
    {
      py::gil_scoped_release release;
      ParallelFor(n, threads_, [&](int e) {
        EnvSlot& s = *slots_[static_cast<std::size_t>(e)];
        s.Reset(seeds ? std::optional<std::uint64_t>((*seeds)[e]) : std::nullopt, variants ? (*variants)[e] : -1);
        WriteObs(s.env().observations(), out + ObsStride() * e);
      });
    }
    py::dict d;
    d["obs"] = obs;
    d["seed"] = EpisodeSeeds();
    d["variant"] = VariantIds();
    return d;
  }

  py::dict Step(const py::object& actions_in) {
    const int n = num_envs(), agents = num_agents();
    const py::array actions = FloatInput(actions_in, {n, agents, 3}, "actions", "(num_envs, agents, 3)");
    {
      const py::buffer_info info = actions.request();
      for (int e = 0; e < n; ++e) {
        for (int i = 0; i < agents; ++i) {
          for (int c = 0; c < 3; ++c) {
            const double v = At(actions, info, (static_cast<py::ssize_t>(e) * agents + i) * 3 + c);
            COOPNAV_THROW_UNLESS(std::isfinite(v), "actions: " << (n > 1 ? "environment " + std::to_string(e) + " " : "")
                                                               << "agent " << i << " component " << c << " is " << v
                                                               << " (must be finite)");
            actions_[static_cast<std::size_t>(e)](i, c) = v;
          }
        }
      }
    }
    for (int e = 0; e < n; ++e) {
      const NavEnv& env = slots_[static_cast<std::size_t>(e)]->env();
      COOPNAV_THROW_UNLESS(env.started(), "step called before reset");
      COOPNAV_THROW_UNLESS(!env.done(), "step called on a finished episode"
                                            << (n > 1 ? " (environment " + std::to_string(e) + ")" : std::string())
                                            << "; call reset");
    }
    StepArrays a = Allocate();
    {
      py::gil_scoped_release release;
      ParallelFor(n, threads_, [&](int e) {
        EnvSlot& s = *slots_[static_cast<std::size_t>(e)];
        Write(s.Step(actions_[static_cast<std::size_t>(e)]), e, &a);
      });
    }
    py::dict d = ToDict(a);
    if (!autoreset_) return d;
    // Auto-reset: the finished episodes' last observations and totals go into the infos, then
    // those environments start their next episode (their streams and round robins continue).
    std::vector<int> finished;
    for (int e = 0; e < n; ++e)
      if (a.done.data()[e]) finished.push_back(e);
    if (finished.empty()) return d;
    FloatArray final_obs(ObsShape());
    std::fill(final_obs.mutable_data(), final_obs.mutable_data() + final_obs.size(), 0.0f);
    DoubleArray episode_return(std::vector<py::ssize_t>{n});
    py::array_t<int> episode_length(std::vector<py::ssize_t>{n});
    std::fill(episode_return.mutable_data(), episode_return.mutable_data() + n, 0.0);
    std::fill(episode_length.mutable_data(), episode_length.mutable_data() + n, 0);
    float* obs = a.obs.mutable_data();
    for (int e : finished) {
      std::memcpy(final_obs.mutable_data() + ObsStride() * e, obs + ObsStride() * e, sizeof(float) * ObsStride());
      episode_return.mutable_data()[e] = slots_[static_cast<std::size_t>(e)]->episode_return();
      episode_length.mutable_data()[e] = slots_[static_cast<std::size_t>(e)]->steps();
    }
    {
      py::gil_scoped_release release;
      ParallelFor(static_cast<int>(finished.size()), threads_, [&](int k) {
        const int e = finished[static_cast<std::size_t>(k)];
        EnvSlot& s = *slots_[static_cast<std::size_t>(e)];
        s.Reset(std::nullopt, -1);
        WriteObs(s.env().observations(), obs + ObsStride() * e);
      });
    }
    d["final_observation"] = final_obs;
    d["episode_return"] = episode_return;
    d["episode_length"] = episode_length;
    return d;
  }

  py::list EpisodeSeeds() const {
    py::list l;
    for (const auto& s : slots_) l.append(s->episode_seed());
    return l;
  }
  py::list VariantIds() const {
    py::list l;
    for (const auto& s : slots_) l.append(s->model().variants()[static_cast<std::size_t>(s->env().state().variant)].id);
    return l;
  }

 private:
  std::vector<py::ssize_t> ObsShape() const { return {num_envs(), num_agents(), window(), obs_dim()}; }
  py::ssize_t ObsStride() const { return static_cast<py::ssize_t>(num_agents()) * window() * obs_dim(); }

  void WriteObs(const MultiAgentObs& o, float* out) const {
    const py::ssize_t block = static_cast<py::ssize_t>(window()) * obs_dim();
    for (int i = 0; i < o.num_agents(); ++i) std::memcpy(out + block * i, o.history[i].data(), sizeof(float) * block);
  }

  StepArrays Allocate() const {
    const py::ssize_t e = num_envs(), n = num_agents();
    StepArrays a;
    a.obs = FloatArray(ObsShape());
    a.reward = DoubleArray(std::vector<py::ssize_t>{e});
    a.team_reward = DoubleArray(std::vector<py::ssize_t>{e});
    a.agent_rewards = DoubleArray(std::vector<py::ssize_t>{e, n});
    a.terminated = BoolArray(std::vector<py::ssize_t>{e, n});
    a.truncated = BoolArray(std::vector<py::ssize_t>{e, n});
    a.done = BoolArray(std::vector<py::ssize_t>{e});
    for (const StepInfoField& field : StepInfoFields()) {
      std::vector<py::ssize_t> shape{e};
      if (field.per_agent) shape.push_back(n);
      if (field.width > 0) shape.push_back(field.width);
      if (field.flag) {
        BoolArray x(shape);
        a.info_data.push_back(x.mutable_data());
        a.info.push_back(std::move(x));
      } else {
        DoubleArray x(shape);
        a.info_data.push_back(x.mutable_data());
        a.info.push_back(std::move(x));
      }
    }
    a.local_optima = BoolArray(std::vector<py::ssize_t>{e, n, kNumLocalOptimaFlags});
    return a;
  }

  // Writes environment e's step into the arrays (no Python calls: runs without the GIL).
  void Write(const StepResult& r, int e, StepArrays* a) const {
    const int n = num_agents();
    const std::size_t en = static_cast<std::size_t>(e) * n;
    WriteObs(r.obs, a->obs.mutable_data() + ObsStride() * e);
    a->reward.mutable_data()[e] = r.reward;
    a->team_reward.mutable_data()[e] = r.team_reward;
    a->done.mutable_data()[e] = r.done;
    for (int i = 0; i < n; ++i) {
      a->agent_rewards.mutable_data()[en + i] = r.agent_rewards[i];
      a->terminated.mutable_data()[en + i] = r.terminated[i] != 0;
      a->truncated.mutable_data()[en + i] = r.truncated[i] != 0;
    }
    const std::vector<StepInfoField>& fields = StepInfoFields();
    for (std::size_t f = 0; f < fields.size(); ++f) {
      const StepInfoField& field = fields[f];
      const int entries = field.per_agent ? n : 1, width = std::max(1, field.width);
      const std::size_t first = static_cast<std::size_t>(e) * entries * width;
      for (int i = 0; i < entries; ++i)
        for (int k = 0; k < width; ++k) {
          const double v = field.value(r.info, i, k);
          const std::size_t j = first + static_cast<std::size_t>(i) * width + k;
          if (field.flag)
            static_cast<bool*>(a->info_data[f])[j] = v != 0.0;
          else
            static_cast<double*>(a->info_data[f])[j] = v;
        }
    }
    for (int i = 0; i < n; ++i)
      LocalOptimaFlagValues(r.info.local_optima[i], a->local_optima.mutable_data() + (en + i) * kNumLocalOptimaFlags);
  }

  static py::dict ToDict(const StepArrays& a) {
    py::dict d;
    d["obs"] = a.obs;
    d["reward"] = a.reward;
    d["team_reward"] = a.team_reward;
    d["agent_rewards"] = a.agent_rewards;
    d["terminated"] = a.terminated;
    d["truncated"] = a.truncated;
    d["done"] = a.done;
    const std::vector<StepInfoField>& fields = StepInfoFields();
    for (std::size_t f = 0; f < fields.size(); ++f) d[fields[f].name] = a.info[f];
    d["local_optima"] = a.local_optima;
    return d;
  }

  EnvConfig config_;
  std::vector<std::unique_ptr<EnvSlot>> slots_;
  std::vector<Eigen::MatrixX3d> actions_;  // (E) each (N, 3), the checked actions of the step
  int threads_ = 1;
  bool autoreset_ = false;
};

// ---- top view -------------------------------------------------------------------------------

// The library's RenderTopView of environment `slot` as an (H, W, 3) uint8 array.
py::array_t<std::uint8_t> RenderTopViewArray(const EnvSlot& slot, double pixels_per_metre) {
  RgbImage image;
  {
    py::gil_scoped_release release;
    image = RenderTopView(slot.model(), slot.env().state(), pixels_per_metre);
  }
  py::array_t<std::uint8_t> out(std::vector<py::ssize_t>{image.height, image.width, 3});
  std::memcpy(out.mutable_data(), image.rgb.data(), image.rgb.size());
  return out;
}

// ---- the trained team -----------------------------------------------------------------------

// A trained team of either algorithm (a run directory, a policy/learner .safetensors with
// config.json beside it, or "builtin") loaded by the library's TrainedTeam::Load, acting through
// its policies and evaluated by EvalTeam::Evaluate, the code behind coopnav-eval.
class TeamPolicy {
 public:
  explicit TeamPolicy(const std::string& path) {
    path_ = path == "builtin" ? BuiltinPolicyDir() : path;
    team_ = EvalTeam::FromRun(path_, path == "builtin" ? "builtin" : "masac");
    trained_ = team_->trained();
    const int width = ObservationLayout(trained_->task().obs).dim();
    obs_.history.assign(static_cast<std::size_t>(num_agents()), ObsMatrix(window(), width));
    obs_.current.resize(num_agents(), width);
  }

  int num_agents() const { return trained_->num_agents(); }
  int window() const { return trained_->task().obs.history; }
  int obs_dim() const { return static_cast<int>(obs_.current.cols()); }
  const std::string& path() const { return path_; }
  const std::string& name() const { return team_->name(); }
  const std::string& algorithm() const { return trained_->algorithm(); }
  // The simulator and task sections the team flies with in evaluation: its training config with
  // the intervention as its eval section says (coopnav-eval's default).
  std::string config_json() const {
    EnvConfig config{trained_->sim(), trained_->task()};
    config.task.intervention.enabled = trained_->default_intervention();
    return EnvConfigToJson(config);
  }

  // history: (agents, K, 33) float32/float64, oldest first; returns (agents, 3) float32 actions.
  FloatArray Act(const py::object& history_in, bool deterministic) {
    const int n = num_agents(), k = window();
    const int d = obs_dim();
    const py::array history = FloatInput(history_in, {n, k, d}, "history", "(agents, K, d_obs)");
    const py::buffer_info info = history.request();
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < k; ++t)
        for (int c = 0; c < d; ++c) {
          const double v = At(history, info, (static_cast<py::ssize_t>(i) * k + t) * d + c);
          COOPNAV_THROW_UNLESS(std::isfinite(v), "history: agent " << i << " step " << t << " feature " << c << " is " << v
                                                                   << " (must be finite)");
          obs_.history[i](t, c) = static_cast<float>(v);
        }
      obs_.current.row(i) = obs_.history[i].row(k - 1);
    }
    Policy& policy = trained_->policy(deterministic);
    {
      py::gil_scoped_release release;
      policy.Act(obs_, rng_, &actions_);
      const Eigen::MatrixXd* gates = policy.gate_weights();
      has_gates_ = gates != nullptr;
      if (gates) gates_ = *gates;
    }
    FloatArray out(std::vector<py::ssize_t>{n, 3});
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) out.mutable_data()[i * 3 + c] = static_cast<float>(actions_(i, c));
    return out;
  }

  // (agents, experts) of the last Act; None for actors without a gate (MAPPO).
  py::object GateWeights() const {
    if (!has_gates_) return py::none();
    DoubleArray out(std::vector<py::ssize_t>{gates_.rows(), gates_.cols()});
    for (Eigen::Index i = 0; i < gates_.rows(); ++i)
      for (Eigen::Index k = 0; k < gates_.cols(); ++k) out.mutable_data()[i * gates_.cols() + k] = gates_(i, k);
    return std::move(out);
  }

  // `coopnav-eval --run PATH --scenario SCENARIO --episodes EPISODES --seed SEED --json`'s text.
  std::string Evaluate(const std::string& scenario, int episodes, std::uint64_t seed) {
    py::gil_scoped_release release;
    return RolloutReportJson(team_->Evaluate(scenario, episodes, seed, team_->default_intervention()));
  }

 private:
  std::string path_;
  std::unique_ptr<EvalTeam> team_;
  TrainedTeam* trained_ = nullptr;  // team_'s
  MultiAgentObs obs_;
  Rng rng_{0};  // the learned policies draw from their learner's streams (restored from the file), not from this
  Eigen::MatrixX3d actions_;
  Eigen::MatrixXd gates_;
  bool has_gates_ = false;
};

// ---- evaluation records ---------------------------------------------------------------------

// The coopnav-eval --json object (RolloutReportJson) of finished episodes.
std::string ReportJson(const std::vector<RolloutEpisode>& episodes, const std::string& scenario,
                       const std::string& policy, bool intervention, bool safety) {
  COOPNAV_THROW_UNLESS(!episodes.empty(), "evaluation_report: no episodes");
  RolloutReport report;
  report.scenario = scenario;
  report.policy = policy;
  report.intervention = intervention;
  report.safety = safety;
  report.records = episodes;
  SummarizeReport(&report);
  return RolloutReportJson(report);
}

}  // namespace
}  // namespace coopnav

PYBIND11_MODULE(_coopnav, m) {
  using namespace coopnav;
  m.doc() = "libcoopnav's binding (use the coopnav package, docs/python.md)";
  py::register_exception<Error>(m, "Error", PyExc_ValueError);

  m.attr("__version__") = std::string(Version());
  m.attr("OBS_DIM") = kObsDim;
  m.attr("OMEGA_BEGIN") = kObsOmegaBegin;
  {
    py::list blocks;
    for (const ObsBlock& b : kObsBlocks) blocks.append(py::make_tuple(b.name, b.begin, b.size, b.low, b.high));
    m.attr("OBS_BLOCKS") = py::tuple(blocks);
    py::list terms, team_terms, collisions, step_info, flags;
    for (int k = 0; k < kNumRewardTerms; ++k) terms.append(ToString(static_cast<RewardTerm>(k)));
    for (int k = 0; k < kNumTeamRewardTerms; ++k) team_terms.append(ToString(static_cast<TeamRewardTerm>(k)));
    for (int k = 0; k < kNumCollisionTypes; ++k) collisions.append(ToString(static_cast<CollisionType>(k)));
    for (const StepInfoField& f : StepInfoFields()) step_info.append(f.name);
    for (const auto& field : kLocalOptimaFlagFields) flags.append(field.name);
    m.attr("REWARD_TERMS") = py::tuple(terms);
    m.attr("TEAM_REWARD_TERMS") = py::tuple(team_terms);
    m.attr("COLLISION_TYPES") = py::tuple(collisions);
    m.attr("STEP_INFO_FIELDS") = py::tuple(step_info);
    m.attr("LOCAL_OPTIMA_FLAGS") = py::tuple(flags);
  }

  m.def("seed_sequence", &EpisodeSeeds, py::arg("seed"), py::arg("count"),
        "The first `count` episode seeds from `seed` (EpisodeSeeds): those of coopnav-eval --seed SEED.");
  m.def("builtin_policy_dir", &BuiltinPolicyDir, "The shipped team's directory (data/policies/builtin).");
  m.def(
      "normalise_config", [](const std::string& text) { return EnvConfigToJson(ParseEnvConfig(text, "config")); },
      py::arg("json_text"), "Every field of the sections obs, reward, intervention, safety and sim, as JSON text.");

  py::class_<RolloutEpisode>(m, "EpisodeRecord", "One finished episode as coopnav-eval records it")
      .def_property_readonly("scenario", [](const RolloutEpisode& e) { return e.record.scenario; })
      .def_property_readonly("variant", [](const RolloutEpisode& e) { return e.record.variant; })
      .def_property_readonly("seed", [](const RolloutEpisode& e) { return e.seed; })
      .def_property_readonly("steps", [](const RolloutEpisode& e) { return e.record.steps; })
      .def_property_readonly("all_arrived", [](const RolloutEpisode& e) { return e.record.AllArrived(); })
      .def_property_readonly("any_collision", [](const RolloutEpisode& e) { return e.record.AnyCollision(); })
      .def_property_readonly("team_return", [](const RolloutEpisode& e) { return e.team_return; });
  m.def(
      "evaluation_report",
      [](const std::vector<RolloutEpisode>& episodes, const std::string& scenario, const std::string& policy,
         bool intervention, bool safety) { return ReportJson(episodes, scenario, policy, intervention, safety); },
      py::arg("episodes"), py::arg("scenario"), py::arg("policy"), py::arg("intervention"), py::arg("safety"),
      "The coopnav-eval --json text (RolloutReportJson) of these episodes.");

  py::class_<BatchEnv>(m, "BatchEnv", "num_envs NavEnvs on one scenario (the core of ParallelEnv and VecEnv)")
      .def(py::init<const std::string&, const std::string&, int, int, bool>(), py::arg("scenario"),
           py::arg("config_json"), py::arg("num_envs"), py::arg("threads"), py::arg("autoreset"))
      .def_property_readonly("num_envs", &BatchEnv::num_envs)
      .def_property_readonly("num_agents", &BatchEnv::num_agents)
      .def_property_readonly("window", &BatchEnv::window)
      .def_property_readonly("obs_dim", &BatchEnv::obs_dim)
      .def_property_readonly(
          "obs_blocks",
          [](const BatchEnv& b) {
            py::list blocks;
            for (const ObsBlock& k : b.obs_layout().blocks())
              blocks.append(py::make_tuple(k.name, k.begin, k.size, k.low, k.high));
            return py::tuple(blocks);
          },
          "(name, first index, size, low, high) of every block of this config's observation layout")
      .def_property_readonly("num_variants", &BatchEnv::num_variants)
      .def_property_readonly("config_json", &BatchEnv::config_json)
      .def_property_readonly("scenario_name", [](const BatchEnv& b) { return b.model().scenario().name; })
      .def_property_readonly("max_steps",
                             [](const BatchEnv& b) { return CappedSteps(b.model().scenario().max_steps, b.model().config().max_steps); })
      .def("reset", &BatchEnv::Reset, py::arg("seeds") = py::none(), py::arg("variants") = py::none())
      .def("step", &BatchEnv::Step, py::arg("actions"))
      .def("episode_seeds", &BatchEnv::EpisodeSeeds)
      .def("variant_ids", &BatchEnv::VariantIds)
      .def(
          "state",
          [](BatchEnv& b, int e) {
            const MultiAgentObs& o = b.slot(e).env().observations();
            COOPNAV_THROW_UNLESS(b.slot(e).env().started(), "state called before reset");
            const Eigen::VectorXf s = GlobalState(o.current);
            FloatArray out(std::vector<py::ssize_t>{s.size()});
            std::memcpy(out.mutable_data(), s.data(), sizeof(float) * s.size());
            return out;
          },
          py::arg("env") = 0, "The centralised critic's state [o_1 || ... || o_N] (N * 33,) float32")
      .def(
          "positions",
          [](BatchEnv& b, int e) {
            const WorldState& s = b.slot(e).env().state();
            DoubleArray out(std::vector<py::ssize_t>{s.num_agents(), 3});
            for (int i = 0; i < s.num_agents(); ++i)
              for (int c = 0; c < 3; ++c) out.mutable_data()[i * 3 + c] = s.position[i](c);
            return out;
          },
          py::arg("env") = 0, "UAV positions (N, 3), metres")
      .def(
          "moving_centers",
          [](BatchEnv& b, int e) {
            const WorldState& s = b.slot(e).env().state();
            const py::ssize_t m = static_cast<py::ssize_t>(s.moving_center.size());
            DoubleArray out(std::vector<py::ssize_t>{m, 3});
            for (py::ssize_t k = 0; k < m; ++k)
              for (int c = 0; c < 3; ++c) out.mutable_data()[k * 3 + c] = s.moving_center[k](c);
            return out;
          },
          py::arg("env") = 0, "Moving-obstacle centres (M, 3), metres")
      .def(
          "decide",
          [](BatchEnv& b, int e, const py::array_t<double, py::array::c_style | py::array::forcecast>& gates) {
            COOPNAV_THROW_UNLESS(gates.ndim() == 2 && gates.shape(0) == b.num_agents(),
                                 "decide: gate_weights must be (agents, experts)");
            Eigen::MatrixXd g(gates.shape(0), gates.shape(1));
            for (Eigen::Index i = 0; i < g.rows(); ++i)
              for (Eigen::Index k = 0; k < g.cols(); ++k) g(i, k) = gates.at(i, k);
            b.slot(e).Decide(&g);
          },
          py::arg("env"), py::arg("gate_weights"), "Counts the gate weights of the next step in the episode record")
      .def(
          "episode_record", [](BatchEnv& b, int e) { return b.slot(e).Finish(); }, py::arg("env") = 0,
          "The finished episode's record (for evaluation_report)")
      .def(
          "render", [](BatchEnv& b, int e, double ppm) { return RenderTopViewArray(b.slot(e), ppm); }, py::arg("env") = 0,
          py::arg("pixels_per_metre") = 10.0);

  py::class_<TeamPolicy>(m, "TeamPolicy", "A trained MASAC or MAPPO team (TrainedTeam::Load, EvalTeam)")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("num_agents", &TeamPolicy::num_agents)
      .def_property_readonly("window", &TeamPolicy::window)
      .def_property_readonly("obs_dim", &TeamPolicy::obs_dim)
      .def_property_readonly("path", &TeamPolicy::path)
      .def_property_readonly("name", &TeamPolicy::name)
      .def_property_readonly("algorithm", &TeamPolicy::algorithm)
      .def_property_readonly("config_json", &TeamPolicy::config_json)
      .def("act", &TeamPolicy::Act, py::arg("history"), py::arg("deterministic") = true)
      .def_property_readonly("gate_weights", &TeamPolicy::GateWeights)
      .def("evaluate", &TeamPolicy::Evaluate, py::arg("scenario"), py::arg("episodes"), py::arg("seed"),
           "The coopnav-eval --json text of `episodes` episodes on `scenario` from `seed` (EvalTeam::Evaluate)");
}
