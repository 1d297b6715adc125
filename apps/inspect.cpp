// coopnav-inspect: look at scenarios without training.
//   coopnav-inspect validate SCENARIO...
//   coopnav-inspect render SCENARIO -o OUT.svg [--variant N]
//   coopnav-inspect lidar SCENARIO [--pos X,Y,Z] [--json]
//   coopnav-inspect rollout SCENARIO --policy greedy|random|follower [--intervention on|off] ...
//   coopnav-inspect generate --type basic|local_optima|dynamic|test --seed N [--size X,Y]
//                            [--agents N] [--pairs N] [-o FILE.json]
//   coopnav-inspect migrate-config FILE... [--check]   flat "intervention" sections -> nested
#include <CLI/CLI.hpp>
#include <cctype>
#include <iostream>
#include <nlohmann/json.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/generator.hpp"
#include "coopnav/env/render.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/intervention/config.hpp"
#include "coopnav/obs/omega.hpp"
#include "rollout_cli.hpp"

namespace {

// "1.5,2,3" -> {1.5, 2, 3}; `flag` and `form` ("X,Y,Z") name the option in the error.
std::vector<double> ParseNumbers(const std::string& text, const std::string& flag, const std::string& form,
                                 std::size_t count) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      COOPNAV_THROW_UNLESS(used == item.size(), "");
    } catch (...) {
      COOPNAV_THROW(flag << ": expected " << form << " numbers, got \"" << text << "\"");
    }
  }
  COOPNAV_THROW_UNLESS(v.size() == count, flag << ": expected " << form << " (" << count << " numbers), got \"" << text << "\"");
  return v;
}

int Validate(const std::vector<std::string>& scenarios) {
  int failures = 0;
  for (const auto& name : scenarios) {
    try {
      const coopnav::Scenario s = coopnav::LoadScenario(name);
      std::cout << name << ": ok (" << coopnav::ToString(s.type) << ", " << s.num_agents() << " agents, "
                << s.pairs.size() << " base pairs, " << s.boxes.size() + s.cylinders.size() << " obstacles, "
                << s.moving.size() << " moving)\n";
    } catch (const coopnav::Error& e) {
      std::cerr << e.what() << "\n";
      ++failures;
    }
  }
  return failures == 0 ? 0 : 1;
}

int Lidar(const std::string& name, const std::string& pos_text, bool json) {
  const coopnav::SimConfig config;
  coopnav::WorldModel model(coopnav::LoadScenario(name), config);
  coopnav::WorldState state = model.MakeState();
  model.Reset(0, 0, &state);
  Eigen::Vector3d pos = state.position[0];
  if (!pos_text.empty()) {
    const std::vector<double> v = ParseNumbers(pos_text, "--pos", "X,Y,Z", 3);
    pos = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  // Only agent 0 is placed; the others are parked where they do not touch the probe point.
  state.position[0] = pos;
  model.UpdateLidar(&state);
  const coopnav::SectorReadings sectors = state.lidar_sectors.row(0).transpose();
  const coopnav::Omega omega = coopnav::ComputeOmega(sectors);
  if (json) {
    nlohmann::json out;
    out["position"] = {pos.x(), pos.y(), pos.z()};
    out["sectors"] = std::vector<float>(sectors.data(), sectors.data() + sectors.size());
    out["omega"] = {{"dead", omega[0]}, {"wall", omega[1]}, {"narrow", omega[2]}, {"open", omega[3]}};
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "position " << pos.transpose() << "\nsectors " << sectors.transpose() << "\nomega dead " << omega[0]
              << " wall " << omega[1] << " narrow " << omega[2] << " open " << omega[3] << "\n";
  }
  return 0;
}

struct GenerateArgs {
  std::string type;
  std::string seed;  // text, so that "-1" is an error rather than 2^64 - 1
  std::string size;  // "X,Y" metres; empty = the library default
  int agents = coopnav::GeneratorOptions{}.agents;
  int pairs = coopnav::GeneratorOptions{}.pairs;
  std::string out;  // empty = stdout
};

int Generate(const GenerateArgs& args) {
  coopnav::GeneratorOptions options;
  if (!args.size.empty()) {
    const std::vector<double> v = ParseNumbers(args.size, "--size", "X,Y", 2);
    options.size = Eigen::Vector2d(v[0], v[1]);
  }
  std::uint64_t seed = 0;
  try {
    std::size_t used = 0;
    COOPNAV_THROW_UNLESS(!args.seed.empty() && std::isdigit(static_cast<unsigned char>(args.seed[0])), "");
    seed = std::stoull(args.seed, &used);
    COOPNAV_THROW_UNLESS(used == args.seed.size(), "");
  } catch (...) {
    COOPNAV_THROW("--seed: expected a non-negative integer below 2^64, got \"" << args.seed << "\"");
  }
  options.agents = args.agents;
  options.pairs = args.pairs;
  const std::string json = coopnav::GenerateScenarioJson(coopnav::ParseScenarioType(args.type), seed, options);
  if (args.out.empty()) std::cout << json;
  else coopnav::WriteFileAtomic(args.out, json);
  return 0;
}

// Rewrites each file's flat "intervention" sections in the nested form (atomically, in place);
// with `check`, writes nothing and fails naming the files that still hold a flat section.
int MigrateConfigs(const std::vector<std::string>& paths, bool check) {
  int stale = 0;
  for (const std::string& path : paths) {
    const std::string text = coopnav::ReadFile(path);
    const std::string migrated = coopnav::MigrateInterventionConfigText(text, path);
    const bool changed = nlohmann::json::parse(text) != nlohmann::json::parse(migrated);
    if (!changed) continue;
    if (check) {
      std::cerr << path << ": flat intervention keys (coopnav-inspect migrate-config " << path << ")\n";
      ++stale;
      continue;
    }
    coopnav::WriteFileAtomic(path, migrated);
    std::cout << "migrated " << path << "\n";
  }
  return stale == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coopnav-inspect: validate, render and probe scenarios"};
  app.require_subcommand(1);
  std::vector<std::string> validate_names;
  auto* validate = app.add_subcommand("validate", "check scenarios; exit 0 if all are valid");
  validate->add_option("scenarios", validate_names, "built-in names or JSON paths")->required();

  std::string render_name, render_out;
  int render_variant = -1;
  auto* render = app.add_subcommand("render", "draw a scenario (top view, pairs, A* paths) as SVG");
  render->add_option("scenario", render_name)->required();
  render->add_option("-o,--output", render_out, "output SVG file")->required();
  render->add_option("--variant", render_variant, "draw only this pair variant index");

  std::string lidar_name, lidar_pos;
  bool lidar_json = false;
  auto* lidar = app.add_subcommand("lidar", "the 8 LiDAR sectors and omega at a point");
  lidar->add_option("scenario", lidar_name)->required();
  lidar->add_option("--pos", lidar_pos, "X,Y,Z in metres (default: first start of the first pair)");
  lidar->add_flag("--json", lidar_json, "print one JSON object");

  GenerateArgs gen;
  auto* generate = app.add_subcommand("generate", "write a procedural scenario of a built-in family (same seed, same file)");
  generate->add_option("--type", gen.type, "basic | local_optima | dynamic | test")->required();
  generate->add_option("--seed", gen.seed, "non-negative integer")->required();
  generate->add_option("--size", gen.size, "arena X,Y in metres, each 10..200 (default 30,30)");
  generate->add_option("--agents", gen.agents, "UAVs per pair, 1..8");
  generate->add_option("--pairs", gen.pairs, "base start-goal pairs, 1..16");
  generate->add_option("-o,--output", gen.out, "output JSON file (default: stdout)");

  std::vector<std::string> migrate_paths;
  bool migrate_check = false;
  auto* migrate = app.add_subcommand(
      "migrate-config", "rewrite flat \"intervention\" sections of config files in the nested form, in place");
  migrate->add_option("files", migrate_paths, "JSON config files")->required();
  migrate->add_flag("--check", migrate_check, "write nothing; exit 1 if a file still holds a flat section");

  coopnav_apps::AddRolloutCommand(app);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*validate) return Validate(validate_names);
    if (*render) {
      const coopnav::Scenario s = coopnav::LoadScenario(render_name);
      coopnav::SvgOptions options;
      options.variant = render_variant;
      options.title = s.name + " (" + coopnav::ToString(s.type) + ")";
      coopnav::WriteFileAtomic(render_out, coopnav::RenderScenarioSvg(s, options));
      return 0;
    }
    if (*lidar) return Lidar(lidar_name, lidar_pos, lidar_json);
    if (*generate) return Generate(gen);
    if (*migrate) return MigrateConfigs(migrate_paths, migrate_check);
  } catch (const std::exception& e) {
    std::cerr << "coopnav-inspect: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
