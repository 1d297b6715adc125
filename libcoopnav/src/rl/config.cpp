#include "coopnav/rl/config.hpp"
#include "rl/config_json.hpp"

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "core/json.hpp"

namespace coopnav {
namespace {

constexpr double kBig = 1e6;

// One list serves the reader and the writer. NUM(name, lo, hi), INT(name, lo, hi), BOOL(name).
#define COOPNAV_MASAC_FIELDS(NUM, INT, BOOL)                                                          \
  INT(window, 1, 1024) INT(hidden, 1, 65536) INT(num_experts, 1, 64) BOOL(moe) INT(critic_hidden, 1, 65536) \
  INT(warmup_steps, 0, 1000000000) INT(update_interval, 1, 1000000) INT(updates_per_interval, 0, 1000000)  \
  INT(batch_size, 1, 1000000) NUM(gamma, 0, 1) NUM(tau, 0, 1) NUM(actor_polyak, 0, 1) NUM(actor_lr, 0, 1) NUM(critic_lr, 0, 1)     \
  NUM(alpha_lr, 0, 1) NUM(initial_alpha, 1e-8, kBig) NUM(target_entropy, -kBig, kBig)                      \
  NUM(max_grad_norm, -kBig, kBig) INT(replay_capacity, 1, 1000000000) BOOL(demo_buffers)                  \
  INT(coop_capacity, 1, 1000000000) INT(scenario_quota, 1, 1000000000) INT(pair_quota, 1, 1000000000)      \
  INT(ind_capacity, 1, 1000000000) INT(tau_gap, 0, 1000000000) NUM(quality_gap_weight, 0, kBig)            \
  NUM(quality_length_weight, 0, kBig) NUM(quality_collision_weight, 0, kBig)                               \
  NUM(duplicate_gap_fraction, 0, 1) INT(duplicate_copies, 1, 16) BOOL(bc) INT(bc_batch_size, 1, 1000000)   \
  NUM(beta_min, 0, kBig) NUM(beta_max, 0, kBig) NUM(bc_lambda, 0, kBig) INT(threads, 1, 256)

#define COOPNAV_READ_NUM(name, lo, hi) r.Number(#name, &config.name, lo, hi);
#define COOPNAV_READ_INT(name, lo, hi) r.Integer(#name, &config.name, lo, hi);
#define COOPNAV_READ_BOOL(name) r.Bool(#name, &config.name);
#define COOPNAV_WRITE_NUM(name, lo, hi) j[#name] = c.name;
#define COOPNAV_WRITE_INT(name, lo, hi) j[#name] = c.name;
#define COOPNAV_WRITE_BOOL(name) j[#name] = c.name;

}  // namespace

void MasacConfig::Validate(const std::string& source) const {
  COOPNAV_THROW_UNLESS(window >= 1, source << ": /window: expected >= 1, got " << window);
  COOPNAV_THROW_UNLESS(hidden >= 1, source << ": /hidden: expected >= 1, got " << hidden);
  COOPNAV_THROW_UNLESS(num_experts >= 1, source << ": /num_experts: expected >= 1, got " << num_experts);
  COOPNAV_THROW_UNLESS(critic_hidden >= 1, source << ": /critic_hidden: expected >= 1, got " << critic_hidden);
  COOPNAV_THROW_UNLESS(batch_size >= 1, source << ": /batch_size: expected >= 1, got " << batch_size);
  COOPNAV_THROW_UNLESS(gamma >= 0.0f && gamma <= 1.0f, source << ": /gamma: expected in [0, 1], got " << gamma);
  COOPNAV_THROW_UNLESS(tau >= 0.0f && tau <= 1.0f, source << ": /tau: expected in [0, 1], got " << tau);
  COOPNAV_THROW_UNLESS(actor_polyak >= 0.0f && actor_polyak <= 1.0f,
                       source << ": /actor_polyak: expected in [0, 1], got " << actor_polyak);
  COOPNAV_THROW_UNLESS(initial_alpha > 0.0f, source << ": /initial_alpha: expected > 0, got " << initial_alpha);
  COOPNAV_THROW_UNLESS(replay_capacity >= 1, source << ": /replay_capacity: expected >= 1, got " << replay_capacity);
  COOPNAV_THROW_UNLESS(pair_quota <= scenario_quota,
                       source << ": /pair_quota: expected <= scenario_quota (" << scenario_quota << "), got "
                              << pair_quota);
  COOPNAV_THROW_UNLESS(scenario_quota <= coop_capacity,
                       source << ": /scenario_quota: expected <= coop_capacity (" << coop_capacity << "), got "
                              << scenario_quota);
  COOPNAV_THROW_UNLESS(ind_capacity >= 1, source << ": /ind_capacity: expected >= 1, got " << ind_capacity);
  COOPNAV_THROW_UNLESS(duplicate_copies >= 1, source << ": /duplicate_copies: expected >= 1, got " << duplicate_copies);
  COOPNAV_THROW_UNLESS(beta_min <= beta_max,
                       source << ": /beta_max: expected >= beta_min (" << beta_min << "), got " << beta_max);
  COOPNAV_THROW_UNLESS(bc_batch_size >= 1, source << ": /bc_batch_size: expected >= 1, got " << bc_batch_size);
  COOPNAV_THROW_UNLESS(threads >= 1, source << ": /threads: expected >= 1, got " << threads);
}

namespace detail {

void ReadMasacConfig(const JsonView& view, MasacConfig* out) {
  view.ExpectObject();
  MasacConfig& config = *out;
  FieldReader r(view);
  COOPNAV_MASAC_FIELDS(COOPNAV_READ_NUM, COOPNAV_READ_INT, COOPNAV_READ_BOOL)
  r.Finish();
  config.Validate(view.Where());
}

}  // namespace detail

MasacConfig ParseMasacConfig(const std::string& json_text, const std::string& source) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  MasacConfig config;
  detail::ReadMasacConfig(detail::JsonView(root, source), &config);
  return config;
}

MasacConfig LoadMasacConfig(const std::string& path) { return ParseMasacConfig(ReadFile(path), path); }

std::string MasacConfigToJson(const MasacConfig& c) {
  detail::Json j = detail::Json::object();
  COOPNAV_MASAC_FIELDS(COOPNAV_WRITE_NUM, COOPNAV_WRITE_INT, COOPNAV_WRITE_BOOL)
  return j.dump(2);
}

}  // namespace coopnav
