// One MASAC update against an independent slow implementation: double-precision forward passes
// written here from the equations (SPEC S9/S10), finite-difference gradients, and Adam's first
// step (which moves every parameter by -lr * sign(gradient)).
#include "coopnav/rl/masac.hpp"

#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"
#include <cmath>
#include <cstdio>
#include <map>

#include "coopnav/nn/safetensors.hpp"
#include "coopnav/obs/layout.hpp"

using coopnav::RlMatrix;
using MatD = Eigen::MatrixXd;
using ParamMap = std::map<std::string, MatD>;

namespace {

ParamMap Params(const coopnav::nn::Module& m) {
  ParamMap out;
  for (const auto& np : m.NamedParameters()) out[np.name] = np.parameter->value.cast<double>();
  return out;
}

MatD Linear(const ParamMap& p, const std::string& name, const MatD& x) {
  MatD y = x * p.at(name + ".weight").transpose();
  y.rowwise() += p.at(name + ".bias").row(0);
  return y;
}
MatD Relu(const MatD& x) { return x.cwiseMax(0.0); }
double Sig(double x) { return 1.0 / (1.0 + std::exp(-x)); }

struct SlowActorOut {
  MatD mu, log_sigma;
};

// The MoE actor of SPEC S9 written directly from the equations.
SlowActorOut SlowActor(const ParamMap& p, const MatD& windows, int k, int hidden, int experts, bool moe) {
  const int b = static_cast<int>(windows.rows()) / k;
  const MatD proj = Relu(Linear(p, "proj", windows));
  MatD h_last(b, hidden);
  const MatD& wih = p.at("lstm.weight_ih_l0");
  const MatD& whh = p.at("lstm.weight_hh_l0");
  const MatD bias = p.at("lstm.bias_ih_l0") + p.at("lstm.bias_hh_l0");
  for (int s = 0; s < b; ++s) {
    Eigen::VectorXd h = Eigen::VectorXd::Zero(hidden), c = Eigen::VectorXd::Zero(hidden);
    for (int t = 0; t < k; ++t) {
      const Eigen::VectorXd z = wih * proj.row(s * k + t).transpose() + whh * h + bias.row(0).transpose();
      for (int j = 0; j < hidden; ++j) {
        const double ig = Sig(z(j)), fg = Sig(z(hidden + j)), gg = std::tanh(z(2 * hidden + j)),
                     og = Sig(z(3 * hidden + j));
        c(j) = fg * c(j) + ig * gg;
        h(j) = og * std::tanh(c(j));
      }
    }
    h_last.row(s) = h.transpose();
  }
  const MatD feat = Relu(Linear(p, "fc", h_last));
  SlowActorOut out;
  if (!moe) {
    out.mu = Linear(p, "experts.0.mu", feat);
    out.log_sigma = Linear(p, "experts.0.log_sigma", feat).cwiseMax(-5.0).cwiseMin(2.0);
    return out;
  }
  MatD omega(b, 4);
  for (int s = 0; s < b; ++s) omega.row(s) = windows.block(s * k + k - 1, coopnav::kObsOmegaBegin, 1, 4);
  MatD logits = Linear(p, "gate.2", Relu(Linear(p, "gate.0", omega)));
  MatD g(b, experts);
  for (int s = 0; s < b; ++s) {
    const double m = logits.row(s).maxCoeff();
    double z = 0;
    for (int e = 0; e < experts; ++e) z += std::exp(logits(s, e) - m);
    for (int e = 0; e < experts; ++e) g(s, e) = std::exp(logits(s, e) - m) / z;
  }
  out.mu = MatD::Zero(b, 3);
  out.log_sigma = MatD::Zero(b, 3);
  for (int e = 0; e < experts; ++e) {
    const std::string name = "experts." + std::to_string(e);
    out.mu += g.col(e).asDiagonal() * Linear(p, name + ".mu", feat);
    out.log_sigma += g.col(e).asDiagonal() * Linear(p, name + ".log_sigma", feat);
  }
  out.log_sigma = out.log_sigma.cwiseMax(-5.0).cwiseMin(2.0);
  return out;
}

// a = tanh(mu + sigma eps) and log pi(a|o) = log N(u; mu, sigma) - sum log(1 - tanh(u)^2).
void SlowSample(const SlowActorOut& o, const MatD& eps, MatD* a, MatD* logp) {
  const int b = static_cast<int>(o.mu.rows());
  *a = MatD(b, 3);
  *logp = MatD::Zero(b, 1);
  for (int s = 0; s < b; ++s)
    for (int j = 0; j < 3; ++j) {
      const double sigma = std::exp(o.log_sigma(s, j));
      const double u = o.mu(s, j) + sigma * eps(s, j);
      const double z = (u - o.mu(s, j)) / sigma;
      (*a)(s, j) = std::tanh(u);
      (*logp)(s, 0) += -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2 * M_PI) - std::log(1 - std::tanh(u) * std::tanh(u));
    }
}

MatD SlowQ(const ParamMap& p, const std::string& q, const MatD& x) {
  return Linear(p, q + ".4", Relu(Linear(p, q + ".2", Relu(Linear(p, q + ".0", x)))));
}

MatD Cat(const MatD& a, const MatD& b) {
  MatD c(a.rows(), a.cols() + b.cols());
  c << a, b;
  return c;
}

// Finite-difference gradient of f over every entry of `p`.
template <typename F>
ParamMap FiniteDiff(ParamMap p, F f) {
  ParamMap g;
  for (auto& kv : p) {
    MatD grad(kv.second.rows(), kv.second.cols());
    for (Eigen::Index i = 0; i < kv.second.size(); ++i) {
      const double keep = kv.second.data()[i];
      const double h = 1e-6;
      kv.second.data()[i] = keep + h;
      const double up = f(p);
      kv.second.data()[i] = keep - h;
      const double down = f(p);
      kv.second.data()[i] = keep;
      grad.data()[i] = (up - down) / (2 * h);
    }
    g[kv.first] = grad;
  }
  return g;
}

// Adam's first step moves each parameter by -lr * g / (|g| + 1e-8): -lr * sign(g) where g is clear.
int CheckAdamFirstStep(const ParamMap& before, const ParamMap& after, const ParamMap& grad, double lr) {
  int checked = 0;
  for (const auto& kv : before) {
    const MatD& g = grad.at(kv.first);
    for (Eigen::Index i = 0; i < g.size(); ++i) {
      const double delta = after.at(kv.first).data()[i] - kv.second.data()[i];
      if (std::abs(g.data()[i]) > 1e-4) {
        INFO(kv.first << "[" << i << "] g=" << g.data()[i] << " delta=" << delta);
        CHECK(delta == Approx(-lr * (g.data()[i] > 0 ? 1.0 : -1.0)).margin(lr * 0.02));
        ++checked;
      }
    }
  }
  return checked;
}

coopnav::MasacConfig TinyConfig(bool moe) {
  coopnav::MasacConfig c;
  c.window = 2;
  c.hidden = 4;
  c.num_experts = 2;
  c.moe = moe;
  c.critic_hidden = 5;
  c.batch_size = 3;
  c.actor_lr = c.critic_lr = 1e-3f;
  c.alpha_lr = 1e-2f;
  c.tau = 0.1f;
  c.gamma = 0.9f;
  return c;
}

coopnav::ReplayBatch RandomBatch(int n, int b, int k, coopnav::Rng& rng) {
  coopnav::ReplayBatch batch;
  auto fill = [&rng](RlMatrix* m, Eigen::Index r, Eigen::Index c, double lo, double hi) {
    m->resize(r, c);
    for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = static_cast<float>(rng.Uniform(lo, hi));
  };
  batch.windows.resize(static_cast<std::size_t>(n));
  batch.next_windows.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    fill(&batch.windows[static_cast<std::size_t>(i)], b * k, 33, 0, 1);
    fill(&batch.next_windows[static_cast<std::size_t>(i)], b * k, 33, 0, 1);
  }
  batch.state.resize(b, n * 33);
  batch.next_state.resize(b, n * 33);
  for (int i = 0; i < n; ++i)
    for (int s = 0; s < b; ++s) {
      batch.state.block(s, i * 33, 1, 33) = batch.windows[static_cast<std::size_t>(i)].row(s * k + k - 1);
      batch.next_state.block(s, i * 33, 1, 33) = batch.next_windows[static_cast<std::size_t>(i)].row(s * k + k - 1);
    }
  fill(&batch.actions, b, n * 3, -1, 1);
  fill(&batch.reward, b, 1, -1, 1);
  batch.done = RlMatrix::Zero(b, 1);
  batch.done(b - 1, 0) = 1.0f;
  batch.scenario_id.assign(static_cast<std::size_t>(b), 0);
  batch.pair_id.assign(static_cast<std::size_t>(b), 0);
  return batch;
}

coopnav::UpdateNoise RandomNoise(int n, int b, coopnav::Rng& rng) {
  coopnav::UpdateNoise noise;
  for (int i = 0; i < n; ++i) {
    RlMatrix e;
    coopnav::FillNormal(rng, b, 3, &e);
    noise.next_eps.push_back(e);
    coopnav::FillNormal(rng, b, 3, &e);
    noise.eps.push_back(e);
  }
  return noise;
}

coopnav::BcBatch RandomBc(int n, int m, int k, float beta, coopnav::Rng& rng) {
  coopnav::BcBatch bc;
  bc.beta = beta;
  for (int i = 0; i < n; ++i) {
    RlMatrix w(m * k, 33), a(m, 3), wt(m, 1);
    for (Eigen::Index j = 0; j < w.size(); ++j) w.data()[j] = static_cast<float>(rng.Uniform());
    for (Eigen::Index j = 0; j < a.size(); ++j) a.data()[j] = static_cast<float>(rng.Uniform(-1, 1));
    for (int j = 0; j < m; ++j) wt(j, 0) = j < m / 2 ? 1.0f / (m / 2) : (1.0f / 3.0f) / (m - m / 2);
    bc.windows.push_back(w);
    bc.actions.push_back(a);
    bc.weights.push_back(wt);
  }
  return bc;
}

void CheckOneUpdateAgainstSlowVersion(bool moe) {
  const int n = 2, b = 3;
  const coopnav::MasacConfig cfg = TinyConfig(moe);
  const int ne = moe ? cfg.num_experts : 1;
  coopnav::Rng rng(42);
  coopnav::MasacLearner learner(cfg, n, rng);
  coopnav::Rng data_rng(7);
  const coopnav::ReplayBatch batch = RandomBatch(n, b, cfg.window, data_rng);
  const coopnav::UpdateNoise noise = RandomNoise(n, b, data_rng);
  const coopnav::BcBatch bc = RandomBc(n, 4, cfg.window, 0.25f, data_rng);

  std::vector<ParamMap> actor_before;
  std::vector<double> alpha_before, log_alpha_before;
  for (int i = 0; i < n; ++i) {
    actor_before.push_back(Params(learner.policy(i).network()));
    alpha_before.push_back(learner.alpha(i));
    log_alpha_before.push_back(learner.log_alpha(i));
  }
  const ParamMap critic_before = Params(learner.critic());
  const ParamMap target_before = Params(learner.critic_target());
  const MatD state = batch.state.cast<double>(), next_state = batch.next_state.cast<double>();
  const MatD actions = batch.actions.cast<double>();

  // Slow critic target.
  MatD next_a(b, 3 * n);
  MatD ent = MatD::Zero(b, 1);
  for (int i = 0; i < n; ++i) {
    MatD a, lp;
    SlowSample(SlowActor(actor_before[static_cast<std::size_t>(i)], batch.next_windows[static_cast<std::size_t>(i)].cast<double>(),
                         cfg.window, cfg.hidden, ne, moe),
               noise.next_eps[static_cast<std::size_t>(i)].cast<double>(), &a, &lp);
    next_a.middleCols(3 * i, 3) = a;
    ent += alpha_before[static_cast<std::size_t>(i)] * lp;
  }
  const MatD xn = Cat(next_state, next_a);
  const MatD qn = SlowQ(target_before, "q1", xn).cwiseMin(SlowQ(target_before, "q2", xn));
  MatD y(b, 1);
  for (int s = 0; s < b; ++s)
    y(s, 0) = batch.reward(s, 0) + cfg.gamma * (1.0 - batch.done(s, 0)) * (qn(s, 0) - ent(s, 0));
  const MatD x = Cat(state, actions);
  auto critic_loss = [&](const ParamMap& p) {
    return (SlowQ(p, "q1", x) - y).squaredNorm() / b + (SlowQ(p, "q2", x) - y).squaredNorm() / b;
  };

  const coopnav::UpdateStats stats = learner.Update(batch, &bc, &noise);

  CHECK(stats.target_mean == Approx(y.mean()).margin(1e-5));
  CHECK(stats.critic_loss == Approx(critic_loss(critic_before)).epsilon(1e-4));
  const ParamMap critic_after = Params(learner.critic());
  CHECK(CheckAdamFirstStep(critic_before, critic_after, FiniteDiff(critic_before, critic_loss), cfg.critic_lr) > 50);

  // Polyak target.
  const ParamMap target_after = Params(learner.critic_target());
  for (const auto& kv : target_before) {
    const MatD expect = (1 - cfg.tau) * kv.second + cfg.tau * critic_after.at(kv.first);
    CHECK((target_after.at(kv.first) - expect).cwiseAbs().maxCoeff() < 1e-6);
  }

  // Actors: agent i's action replaced by its fresh sample, the others from the batch.
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const MatD win = batch.windows[k].cast<double>(), eps = noise.eps[k].cast<double>();
    const MatD bc_win = bc.windows[k].cast<double>(), bc_a = bc.actions[k].cast<double>();
    const MatD bc_w = bc.weights[k].cast<double>();
    double lp_mean = 0;
    auto actor_loss = [&](const ParamMap& p) {
      MatD a, lp;
      SlowSample(SlowActor(p, win, cfg.window, cfg.hidden, ne, moe), eps, &a, &lp);
      lp_mean = lp.mean();
      MatD joint = actions;
      joint.middleCols(3 * i, 3) = a;
      const MatD xa = Cat(state, joint);
      const MatD q = SlowQ(critic_after, "q1", xa).cwiseMin(SlowQ(critic_after, "q2", xa));
      const double sac = (alpha_before[k] * lp - q).mean();
      const MatD det = SlowActor(p, bc_win, cfg.window, cfg.hidden, ne, moe).mu.array().tanh().matrix();
      const double bc_loss = ((det - bc_a).rowwise().squaredNorm().array() * bc_w.array()).sum();
      return sac + bc.beta * bc_loss;
    };
    CHECK(stats.actor_loss[k] == Approx(actor_loss(actor_before[k])).epsilon(1e-4));
    const double lp0 = lp_mean;
    CHECK(stats.log_prob_mean[k] == Approx(lp0).epsilon(1e-4));
    CHECK(CheckAdamFirstStep(actor_before[k], Params(learner.policy(i).network()),
                             FiniteDiff(actor_before[k], actor_loss), cfg.actor_lr) > 50);
    // Temperature: d/dlog_alpha [-log_alpha (lp + H)] = -(lp + H).
    const double g = -(lp0 + cfg.target_entropy);
    CHECK(learner.log_alpha(i) == Approx(log_alpha_before[k] - cfg.alpha_lr * (g > 0 ? 1 : -1)).margin(1e-5));
    CHECK(stats.gate_mean[k].size() == static_cast<std::size_t>(ne));
  }
}

}  // namespace

TEST_CASE("One MASAC update matches the slow implementation (MoE actors, BC on)", "[rl][masac]") {
  CheckOneUpdateAgainstSlowVersion(true);
}

TEST_CASE("One MASAC update matches the slow implementation (single-head actors)", "[rl][masac]") {
  CheckOneUpdateAgainstSlowVersion(false);
}

TEST_CASE("MASAC updates do not depend on the thread count", "[rl][masac]") {
  auto run = [](int threads) {
    coopnav::MasacConfig cfg = TinyConfig(true);
    cfg.threads = threads;
    coopnav::Rng rng(5);
    coopnav::MasacLearner learner(cfg, 2, rng);
    coopnav::Rng data_rng(9);
    const auto batch = RandomBatch(2, 8, cfg.window, data_rng);
    const auto bc = RandomBc(2, 4, cfg.window, 0.1f, data_rng);
    for (int u = 0; u < 5; ++u) learner.Update(batch, &bc);
    std::uint64_t h = coopnav::nn::HashParameters(learner.critic());
    for (int i = 0; i < 2; ++i) h ^= coopnav::nn::HashParameters(learner.policy(i).network()) * (i + 3);
    return std::make_pair(h, learner.log_alpha(1));
  };
  const auto one = run(1), two = run(2);
  CHECK(one.first == two.first);
  CHECK(one.second == two.second);
}

TEST_CASE("MasacLearner state round-trips through safetensors", "[rl][masac]") {
  const coopnav::MasacConfig cfg = TinyConfig(true);
  coopnav::Rng rng(1), other(2), data_rng(3);
  coopnav::MasacLearner a(cfg, 2, rng), b(cfg, 2, other);
  const auto batch = RandomBatch(2, 4, cfg.window, data_rng);
  a.Update(batch);
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/rl_state_test.safetensors";
  a.Save(path);
  b.Load(path);
  std::remove(path.c_str());
  const auto ta = a.StateTensors(), tb = b.StateTensors();
  REQUIRE(ta.size() == tb.size());
  for (const auto& kv : ta) CHECK(kv.second.data == tb.at(kv.first).data);
  const auto sa = a.Update(batch), sb = b.Update(batch);
  CHECK(sa.critic_loss == sb.critic_loss);
  CHECK(sa.actor_loss == sb.actor_loss);
  CHECK(coopnav::nn::HashParameters(a.policy(0).network()) == coopnav::nn::HashParameters(b.policy(0).network()));
}

TEST_CASE("A learning-rate scale steps like a learner configured with the scaled rates", "[rl][masac]") {
  auto run = [](float lr_factor, float scale) {
    coopnav::MasacConfig cfg = TinyConfig(true);
    cfg.actor_lr *= lr_factor;
    cfg.critic_lr *= lr_factor;
    cfg.alpha_lr *= lr_factor;
    coopnav::Rng rng(5);
    coopnav::MasacLearner learner(cfg, 2, rng);
    if (scale != 1.0f) learner.set_learning_rate_scale(scale);
    coopnav::Rng data_rng(9);
    const auto batch = RandomBatch(2, 8, cfg.window, data_rng);
    const auto bc = RandomBc(2, 4, cfg.window, 0.1f, data_rng);
    for (int u = 0; u < 3; ++u) learner.Update(batch, &bc);
    return learner.StateTensors();
  };
  // Halving is exact in binary floating point, so the two must agree bit for bit.
  const auto scaled = run(1.0f, 0.5f), configured = run(0.5f, 1.0f), full = run(1.0f, 1.0f);
  REQUIRE(scaled.size() == configured.size());
  for (const auto& kv : scaled) {
    INFO(kv.first);
    CHECK(kv.second.data == configured.at(kv.first).data);
  }
  int differ = 0;  // and the scale does change the steps
  for (const auto& kv : scaled) differ += kv.second.data != full.at(kv.first).data;
  CHECK(differ > 0);
  coopnav::Rng rng(1);
  coopnav::MasacLearner learner(TinyConfig(true), 2, rng);
  CHECK_THROWS_AS(learner.set_learning_rate_scale(0.0f), coopnav::Error);
  CHECK_THROWS_AS(learner.set_learning_rate_scale(std::nanf("")), coopnav::Error);
}

TEST_CASE("rl.actor_polyak keeps an averaged actor that the deterministic policy flies", "[rl][masac]") {
  coopnav::Rng data_rng(9);
  const auto batch = RandomBatch(2, 8, 2, data_rng);
  const auto bc = RandomBc(2, 4, 2, 0.1f, data_rng);
  RlMatrix window(2, coopnav::kObsDim);
  for (Eigen::Index i = 0; i < window.size(); ++i) window.data()[i] = static_cast<float>(data_rng.Uniform(-1, 1));
  const std::vector<RlMatrix> windows = {window, window};
  auto make = [](float actor_polyak) {
    coopnav::MasacConfig cfg = TinyConfig(true);
    cfg.actor_polyak = actor_polyak;
    coopnav::Rng rng(5);
    return std::make_unique<coopnav::MasacLearner>(cfg, 2, rng);
  };
  auto act = [&](coopnav::MasacLearner& l) {
    RlMatrix a;
    l.Act(windows, /*deterministic=*/true, &a);
    return a;
  };
  auto off = make(0.0f), full = make(1.0f), slow = make(0.25f);
  const RlMatrix initial = act(*off);
  // The averaged actor starts as a copy: every learner acts alike before any update.
  CHECK(act(*full) == initial);
  CHECK(act(*slow) == initial);
  coopnav::nn::TensorMap before = slow->StateTensors();
  for (auto* l : {off.get(), full.get(), slow.get()}) l->Update(batch, &bc);
  // Training is unchanged by the option: the online actors and critics agree bit for bit.
  const auto t_off = off->StateTensors(), t_slow = slow->StateTensors();
  for (const auto& kv : t_off) {
    INFO(kv.first);
    CHECK(kv.second.data == t_slow.at(kv.first).data);
  }
  // tau 1 tracks the online actor; tau 0.25 mixes old and new weights.
  CHECK(act(*full) == act(*off));
  const RlMatrix averaged = act(*slow);
  CHECK(averaged != act(*off));
  CHECK(averaged != initial);
  int checked = 0;
  for (const auto& kv : t_slow) {
    const std::string name = kv.first;
    const auto at = name.find(".actor_avg.");
    if (at == std::string::npos) continue;
    const std::string online = name.substr(0, at) + ".actor." + name.substr(at + 11);
    const auto& old_avg = before.at(name).data;
    const auto& new_online = t_slow.at(online).data;
    for (std::size_t k = 0; k < kv.second.data.size(); ++k, ++checked)
      REQUIRE(kv.second.data[k] == Approx(0.75f * old_avg[k] + 0.25f * new_online[k]).margin(1e-7));
  }
  CHECK(checked > 0);
  // Checkpoints carry it, and a learner configured with it refuses a checkpoint without it.
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/rl_polyak_test.safetensors";
  slow->Save(path);
  auto restored = make(0.25f);
  restored->Load(path);
  CHECK(act(*restored) == averaged);
  off->Save(path);
  CHECK_THROWS_WITH(make(0.25f)->Load(path), Catch::Contains("actor_avg"));
  std::remove(path.c_str());
  coopnav::MasacConfig bad = TinyConfig(true);
  bad.actor_polyak = 1.5f;
  CHECK_THROWS_WITH(bad.Validate("cfg.json"), Catch::Contains("/actor_polyak"));
}

TEST_CASE("A learner file records a non-paper observation layout and another layout refuses it", "[rl][masac][layout]") {
  const coopnav::MasacConfig cfg = TinyConfig(true);
  coopnav::ObsLayout wide;
  wide.Append("extra", 4, -1.0f, 1.0f);
  coopnav::Rng r1(1), r2(2), r3(3);
  coopnav::MasacLearner paper(cfg, 2, r1), guided(cfg, 2, r2, wide), guided_too(cfg, 2, r3, wide);
  CHECK(guided.obs_layout().dim() == 37);
  const std::string dir = std::string(COOPNAV_BINARY_DIR) + "/";
  const std::string paper_path = dir + "rl_layout_paper.safetensors", wide_path = dir + "rl_layout_wide.safetensors";
  paper.Save(paper_path);
  guided.Save(wide_path);
  // The paper layout writes no layout key (its files are what they were); the other records itself.
  CHECK(coopnav::nn::LoadSafetensors(paper_path).metadata.count("obs_layout") == 0);
  CHECK(coopnav::nn::LoadSafetensors(wide_path).metadata.at("obs_layout") == wide.Describe());
  guided_too.Load(wide_path);
  CHECK(coopnav::nn::HashParameters(guided_too.policy(1).network()) == coopnav::nn::HashParameters(guided.policy(1).network()));
  CHECK_THROWS_WITH(paper.Load(wide_path),
                    Catch::Contains("rl_layout_wide.safetensors: trained on the observation layout " + wide.Describe()) &&
                        Catch::Contains("this config's layout is " + coopnav::ObsLayout::Paper().Describe()));
  CHECK_THROWS_WITH(guided.Load(paper_path), Catch::Contains("trained on the observation layout " +
                                                             coopnav::ObsLayout::Paper().Describe()));
  std::remove(paper_path.c_str());
  std::remove(wide_path.c_str());
}
