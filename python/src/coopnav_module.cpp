// coopnav._coopnav: the pybind11 binding of libcoopnav behind the Python package (docs/python.md).
// Thin on purpose: a batch of NavEnvs stepped from numpy arrays, the trained team's actors and the
// evaluation's records and report. The PettingZoo-style dicts, the spaces and the seeding rules
// live in python/coopnav/__init__.py.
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
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/core/version.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/run.hpp"
#include "coopnav/train/trainer.hpp"
#include "core/json.hpp"
#include "env/config_json.hpp"
#include "task/config_json.hpp"

namespace py = pybind11;

namespace coopnav {
namespace {

using FloatArray = py::array_t<float, py::array::c_style>;
using DoubleArray = py::array_t<double, py::array::c_style>;
using BoolArray = py::array_t<bool, py::array::c_style>;

// ---- configuration --------------------------------------------------------------------------

// What one environment runs with: the "sim" section and the task sections.
struct EnvSetup {
  SimConfig sim;
  TaskConfig task;
};

// A JSON object with any of the sections obs, reward, intervention, safety and sim, read by the
// library's own section readers (strict: unknown keys, ranges; messages name `source` and the
// JSON pointer). Empty text: every default.
EnvSetup ParseEnvSetup(const std::string& text, const std::string& source) {
  EnvSetup out;
  if (text.empty()) return out;
  detail::Json root = detail::ParseJsonStrict(text, source);
  {
    const detail::JsonView view(root, source);
    view.ExpectObject();
    view.ExpectOnlyKeys({"obs", "reward", "intervention", "safety", "sim"});
    if (view.Has("sim")) detail::ReadConfig(view["sim"], &out.sim);
  }
  root.erase("sim");
  detail::ReadConfig(detail::JsonView(root, source), &out.task);
  return out;
}

std::string EnvSetupJson(const EnvSetup& setup) {
  detail::Json j = detail::ConfigJson(setup.task);
  j["sim"] = detail::ConfigJson(setup.sim);
  return j.dump();
}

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

// One NavEnv on one scenario with its seed stream and pair-variant round robin, recording its
// episode as RunRollouts does (EpisodeRecorder), so the evaluation's metrics come from the same code.
class EnvSlot {
 public:
  EnvSlot(const std::string& scenario, const EnvSetup& setup) : env_(setup.sim, setup.task) {
    scenario_ = env_.ScenarioIndex(scenario);
    lengths_ = ShortestPathLengths(env_.model(scenario_), setup.sim);
  }

  // seed set: the stream restarts at it and the round robin at variant 0 (as RunRollouts does for
  // `coopnav-eval --seed`); variant >= 0 flies that variant (the round robin continues after it).
  void Reset(std::optional<std::uint64_t> seed, int variant) {
    if (seed) {
      stream_ = *seed;
      next_variant_ = 0;
    }
    const int v = variant >= 0 ? variant : next_variant_;
    const int count = num_variants();
    COOPNAV_THROW_UNLESS(v < count, "reset: variant " << v << " is out of range [0, " << count << ") of "
                                                      << env_.model(scenario_).scenario().name);
    std::uint64_t next = stream_;
    const std::uint64_t episode_seed = SplitMix64(next);
    env_.Reset(episode_seed, scenario_, v);
    stream_ = next;
    episode_seed_ = episode_seed;
    next_variant_ = (v + 1) % count;
    recorder_.Begin(env_, episode_seed, lengths_[static_cast<std::size_t>(v)]);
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
  std::uint64_t stream_ = 0;
  std::uint64_t episode_seed_ = 0;
  int next_variant_ = 0;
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
  DoubleArray reward_terms;   // (E, N, kNumRewardTerms)
  DoubleArray team_terms;     // (E, kNumTeamRewardTerms)
  BoolArray collisions;       // (E, N, 3) static, agent, dynamic
  BoolArray arrived, intervention, triggered, dead_end;  // (E, N)
  BoolArray local_optima;     // (E, N, 5) hover, repeat, block, wander, stall
  DoubleArray executed_actions, proposed_actions;  // (E, N, 3)
  BoolArray safety_corrected, safety_feasible;     // (E, N)
  DoubleArray safety_correction;                   // (E, N)
};

class BatchEnv {
 public:
  BatchEnv(const std::string& scenario, const std::string& config_json, int num_envs, int threads, bool autoreset)
      : threads_(threads), autoreset_(autoreset) {
    COOPNAV_THROW_UNLESS(num_envs >= 1 && num_envs <= 4096, "num_envs must be in [1, 4096], got " << num_envs);
    COOPNAV_THROW_UNLESS(threads >= 1 && threads <= 256, "threads must be in [1, 256], got " << threads);
    setup_ = ParseEnvSetup(config_json, "config");
    slots_.reserve(static_cast<std::size_t>(num_envs));
    for (int e = 0; e < num_envs; ++e) slots_.push_back(std::make_unique<EnvSlot>(scenario, setup_));
    actions_.assign(static_cast<std::size_t>(num_envs), Eigen::MatrixX3d::Zero(num_agents(), 3));
  }

  int num_envs() const { return static_cast<int>(slots_.size()); }
  int num_agents() const { return slots_.front()->num_agents(); }
  int window() const { return setup_.task.obs.history; }
  int num_variants() const { return slots_.front()->num_variants(); }
  std::string config_json() const { return EnvSetupJson(setup_); }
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
  std::vector<py::ssize_t> ObsShape() const { return {num_envs(), num_agents(), window(), kObsDim}; }
  py::ssize_t ObsStride() const { return static_cast<py::ssize_t>(num_agents()) * window() * kObsDim; }

  void WriteObs(const MultiAgentObs& o, float* out) const {
    const py::ssize_t block = static_cast<py::ssize_t>(window()) * kObsDim;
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
    a.reward_terms = DoubleArray(std::vector<py::ssize_t>{e, n, kNumRewardTerms});
    a.team_terms = DoubleArray(std::vector<py::ssize_t>{e, kNumTeamRewardTerms});
    a.collisions = BoolArray(std::vector<py::ssize_t>{e, n, kNumCollisionTypes});
    a.arrived = BoolArray(std::vector<py::ssize_t>{e, n});
    a.intervention = BoolArray(std::vector<py::ssize_t>{e, n});
    a.triggered = BoolArray(std::vector<py::ssize_t>{e, n});
    a.dead_end = BoolArray(std::vector<py::ssize_t>{e, n});
    a.local_optima = BoolArray(std::vector<py::ssize_t>{e, n, 5});
    a.executed_actions = DoubleArray(std::vector<py::ssize_t>{e, n, 3});
    a.proposed_actions = DoubleArray(std::vector<py::ssize_t>{e, n, 3});
    a.safety_corrected = BoolArray(std::vector<py::ssize_t>{e, n});
    a.safety_feasible = BoolArray(std::vector<py::ssize_t>{e, n});
    a.safety_correction = DoubleArray(std::vector<py::ssize_t>{e, n});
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
    for (int k = 0; k < kNumTeamRewardTerms; ++k) a->team_terms.mutable_data()[e * kNumTeamRewardTerms + k] = r.info.team_terms[k];
    const StepInfo& info = r.info;
    for (int i = 0; i < n; ++i) {
      const std::size_t j = en + i;
      a->agent_rewards.mutable_data()[j] = r.agent_rewards[i];
      a->terminated.mutable_data()[j] = r.terminated[i] != 0;
      a->truncated.mutable_data()[j] = r.truncated[i] != 0;
      for (int k = 0; k < kNumRewardTerms; ++k) a->reward_terms.mutable_data()[j * kNumRewardTerms + k] = info.reward_terms[i][k];
      for (int k = 0; k < kNumCollisionTypes; ++k) a->collisions.mutable_data()[j * kNumCollisionTypes + k] = info.collisions[i][k] != 0;
      a->arrived.mutable_data()[j] = info.arrived[i] != 0;
      a->intervention.mutable_data()[j] = info.intervention_active[i] != 0;
      a->triggered.mutable_data()[j] = info.local_optima_triggered[i] != 0;
      a->dead_end.mutable_data()[j] = info.dead_end[i] != 0;
      const LocalOptimaFlags& f = info.local_optima[i];
      bool* lo = a->local_optima.mutable_data() + j * 5;
      lo[0] = f.hover, lo[1] = f.repeat, lo[2] = f.block, lo[3] = f.wander, lo[4] = f.stall;
      for (int c = 0; c < 3; ++c) {
        a->executed_actions.mutable_data()[j * 3 + c] = info.executed_actions(i, c);
        a->proposed_actions.mutable_data()[j * 3 + c] = info.proposed_actions(i, c);
      }
      a->safety_corrected.mutable_data()[j] = info.safety[i].corrected;
      a->safety_feasible.mutable_data()[j] = info.safety[i].feasible;
      a->safety_correction.mutable_data()[j] = info.safety[i].correction;
    }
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
    d["reward_terms"] = a.reward_terms;
    d["team_terms"] = a.team_terms;
    d["collisions"] = a.collisions;
    d["arrived"] = a.arrived;
    d["intervention"] = a.intervention;
    d["local_optima_triggered"] = a.triggered;
    d["dead_end"] = a.dead_end;
    d["local_optima"] = a.local_optima;
    d["executed_actions"] = a.executed_actions;
    d["proposed_actions"] = a.proposed_actions;
    d["safety_corrected"] = a.safety_corrected;
    d["safety_feasible"] = a.safety_feasible;
    d["safety_correction"] = a.safety_correction;
    return d;
  }

  EnvSetup setup_;
  std::vector<std::unique_ptr<EnvSlot>> slots_;
  std::vector<Eigen::MatrixX3d> actions_;  // (E) each (N, 3), the checked actions of the step
  int threads_ = 1;
  bool autoreset_ = false;
};

// ---- top view -------------------------------------------------------------------------------

// An RGB image (H, W, 3) of the arena from above at the take-off altitude: static obstacles by
// the library's StaticDistance2D (the same geometry the A* grid uses), moving boxes, goals and
// UAVs (red: collided at the last step). North (+y) is up.
py::array_t<std::uint8_t> RenderTopView(const EnvSlot& slot, double pixels_per_metre) {
  COOPNAV_THROW_UNLESS(pixels_per_metre > 0 && pixels_per_metre <= 100,
                       "render: pixels_per_metre must be in (0, 100], got " << pixels_per_metre);
  const WorldModel& model = slot.model();
  const Scenario& s = model.scenario();
  const SimConfig& sim = slot.env().sim_config();
  const double x0 = s.bounds_min.x(), y0 = s.bounds_min.y();
  const int w = std::max(1, static_cast<int>(std::ceil((s.bounds_max.x() - x0) * pixels_per_metre)));
  const int h = std::max(1, static_cast<int>(std::ceil((s.bounds_max.y() - y0) * pixels_per_metre)));
  COOPNAV_THROW_UNLESS(static_cast<long>(w) * h <= 16'000'000, "render: image of " << w << " x " << h << " pixels is too large");
  py::array_t<std::uint8_t> image(std::vector<py::ssize_t>{h, w, 3});
  std::uint8_t* px = image.mutable_data();
  auto centre = [&](int col, int row) {
    return Eigen::Vector2d(x0 + (col + 0.5) / pixels_per_metre, y0 + (h - 1 - row + 0.5) / pixels_per_metre);
  };
  auto paint = [&](int col, int row, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    std::uint8_t* p = px + (static_cast<std::size_t>(row) * w + col) * 3;
    p[0] = r, p[1] = g, p[2] = b;
  };
  const WorldState& state = slot.env().state();
  {
    py::gil_scoped_release release;
    for (int row = 0; row < h; ++row)
      for (int col = 0; col < w; ++col) {
        const bool blocked = StaticDistance2D(s, centre(col, row), sim.uav.takeoff_z) < 0.0;
        const std::uint8_t v = blocked ? 60 : 245;
        paint(col, row, v, v, v);
      }
    // Everything else is drawn inside its own bounding box of pixels.
    auto fill = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, auto inside, std::uint8_t r,
                    std::uint8_t g, std::uint8_t b) {
      const int c0 = std::max(0, static_cast<int>(std::floor((lo.x() - x0) * pixels_per_metre)));
      const int c1 = std::min(w - 1, static_cast<int>(std::ceil((hi.x() - x0) * pixels_per_metre)));
      const int r0 = std::max(0, h - 1 - static_cast<int>(std::ceil((hi.y() - y0) * pixels_per_metre)));
      const int r1 = std::min(h - 1, h - 1 - static_cast<int>(std::floor((lo.y() - y0) * pixels_per_metre)));
      for (int row = r0; row <= r1; ++row)
        for (int col = c0; col <= c1; ++col)
          if (inside(centre(col, row))) paint(col, row, r, g, b);
    };
    if (state.started) {
      for (std::size_t m = 0; m < s.moving.size() && m < state.moving_center.size(); ++m) {
        const Eigen::Vector2d c = state.moving_center[m].head<2>(), half = s.moving[m].size.head<2>() / 2;
        fill(c - half, c + half, [](const Eigen::Vector2d&) { return true; }, 230, 140, 20);
      }
      const double ring = std::max(0.15, 1.5 / pixels_per_metre);
      for (int i = 0; i < state.num_agents(); ++i) {
        const Eigen::Vector2d g = state.goal[i].head<2>();
        const double r_goal = sim.uav.r_goal;
        fill(g.array() - r_goal, g.array() + r_goal,
             [&](const Eigen::Vector2d& p) { return std::abs((p - g).norm() - r_goal) < ring; }, 40, 160, 60);
      }
      for (int i = 0; i < state.num_agents(); ++i) {
        const Eigen::Vector2d p = state.position[i].head<2>();
        const double r = std::max(sim.uav.radius, 1.0 / pixels_per_metre);
        bool hit = false;
        for (char c : state.collided[i]) hit = hit || c != 0;
        fill(p.array() - r, p.array() + r, [&](const Eigen::Vector2d& q) { return (q - p).norm() <= r; },
             hit ? 220 : 30, hit ? 30 : 90, hit ? 30 : 220);
      }
    }
  }
  return image;
}

// ---- the trained team -----------------------------------------------------------------------

// A MASAC team (a run directory, a policy/learner .safetensors with config.json beside it, or
// "builtin") loaded by the library's LoadTrainedLearner, acting through LearnedPolicy.
class TeamPolicy {
 public:
  explicit TeamPolicy(const std::string& path) {
    path_ = path == "builtin" ? BuiltinPolicyDir() : path;
    learner_ = LoadTrainedLearner(path_, &config_);
    const std::string name = path == "builtin" ? "builtin" : "masac";
    deterministic_ = std::make_unique<LearnedPolicy>(learner_.get(), /*deterministic=*/true, name);
    stochastic_ = std::make_unique<LearnedPolicy>(learner_.get(), /*deterministic=*/false, name);
    obs_.history.assign(static_cast<std::size_t>(num_agents()), ObsMatrix(window(), kObsDim));
    obs_.current.resize(num_agents(), kObsDim);
  }

  int num_agents() const { return learner_->num_agents(); }
  int window() const { return config_.rl.window; }
  const std::string& path() const { return path_; }
  std::string name() const { return deterministic_->name(); }
  // The simulator and task sections the team flies with in evaluation: its training config with
  // the intervention as its eval section says (coopnav-eval's default).
  std::string config_json() const {
    EnvSetup setup{config_.sim, config_.task};
    setup.task.intervention.enabled = config_.eval.intervention;
    return EnvSetupJson(setup);
  }

  // history: (agents, K, 33) float32/float64, oldest first; returns (agents, 3) float32 actions.
  FloatArray Act(const py::object& history_in, bool deterministic) {
    const int n = num_agents(), k = window();
    const py::array history = FloatInput(history_in, {n, k, kObsDim}, "history", "(agents, K, 33)");
    const py::buffer_info info = history.request();
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < k; ++t)
        for (int c = 0; c < kObsDim; ++c) {
          const double v = At(history, info, (static_cast<py::ssize_t>(i) * k + t) * kObsDim + c);
          COOPNAV_THROW_UNLESS(std::isfinite(v), "history: agent " << i << " step " << t << " feature " << c << " is " << v
                                                                   << " (must be finite)");
          obs_.history[i](t, c) = static_cast<float>(v);
        }
      obs_.current.row(i) = obs_.history[i].row(k - 1);
    }
    LearnedPolicy& policy = deterministic ? *deterministic_ : *stochastic_;
    {
      py::gil_scoped_release release;
      policy.Act(obs_, rng_, &actions_);
      gates_ = *policy.gate_weights();
    }
    FloatArray out(std::vector<py::ssize_t>{n, 3});
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) out.mutable_data()[i * 3 + c] = static_cast<float>(actions_(i, c));
    return out;
  }

  DoubleArray GateWeights() const {
    DoubleArray out(std::vector<py::ssize_t>{gates_.rows(), gates_.cols()});
    for (Eigen::Index i = 0; i < gates_.rows(); ++i)
      for (Eigen::Index k = 0; k < gates_.cols(); ++k) out.mutable_data()[i * gates_.cols() + k] = gates_(i, k);
    return out;
  }

 private:
  std::string path_;
  TrainConfig config_;
  std::unique_ptr<MasacLearner> learner_;
  std::unique_ptr<LearnedPolicy> deterministic_, stochastic_;
  MultiAgentObs obs_;
  Rng rng_{0};  // LearnedPolicy draws from each agent's own stream (restored from the file), not from this
  Eigen::MatrixX3d actions_;
  Eigen::MatrixXd gates_;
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
    py::list terms, team_terms, collisions;
    for (int k = 0; k < kNumRewardTerms; ++k) terms.append(ToString(static_cast<RewardTerm>(k)));
    for (int k = 0; k < kNumTeamRewardTerms; ++k) team_terms.append(ToString(static_cast<TeamRewardTerm>(k)));
    for (int k = 0; k < kNumCollisionTypes; ++k) collisions.append(ToString(static_cast<CollisionType>(k)));
    m.attr("REWARD_TERMS") = py::tuple(terms);
    m.attr("TEAM_REWARD_TERMS") = py::tuple(team_terms);
    m.attr("COLLISION_TYPES") = py::tuple(collisions);
    m.attr("LOCAL_OPTIMA_FLAGS") = py::make_tuple("hover", "repeat", "block", "wander", "stall");
  }

  m.def(
      "seed_sequence",
      [](std::uint64_t seed, int count) {
        COOPNAV_THROW_UNLESS(count >= 0, "seed_sequence: count must be >= 0, got " << count);
        std::vector<std::uint64_t> out;
        for (int k = 0; k < count; ++k) out.push_back(SplitMix64(seed));
        return out;
      },
      py::arg("seed"), py::arg("count"),
      "The first `count` outputs of SplitMix64 from state `seed`: the episode seeds of coopnav-eval --seed SEED.");
  m.def("builtin_policy_dir", &BuiltinPolicyDir, "The shipped team's directory (data/policies/builtin).");
  m.def(
      "normalise_config", [](const std::string& text) { return EnvSetupJson(ParseEnvSetup(text, "config")); },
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
          "render", [](BatchEnv& b, int e, double ppm) { return RenderTopView(b.slot(e), ppm); }, py::arg("env") = 0,
          py::arg("pixels_per_metre") = 10.0);

  py::class_<TeamPolicy>(m, "TeamPolicy", "A trained MASAC team (LoadTrainedLearner + LearnedPolicy)")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("num_agents", &TeamPolicy::num_agents)
      .def_property_readonly("window", &TeamPolicy::window)
      .def_property_readonly("path", &TeamPolicy::path)
      .def_property_readonly("name", &TeamPolicy::name)
      .def_property_readonly("config_json", &TeamPolicy::config_json)
      .def("act", &TeamPolicy::Act, py::arg("history"), py::arg("deterministic") = true)
      .def_property_readonly("gate_weights", &TeamPolicy::GateWeights);
}
