#include "coopnav/train/config.hpp"

#include <algorithm>
#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "train/config_json.hpp"

namespace coopnav {
namespace detail {

namespace {
// A config read as algorithm `name`'s may say so in "algorithm"; any other name fails there
// (TrainFromConfig picks the reader from that key: train/algorithms.hpp).
void ExpectAlgorithm(JsonReadArchive* a, const char* name) {
  if (!a->Has("algorithm")) return;
  const JsonView v = a->view()["algorithm"];
  const std::string given = v.String();
  if (given != name) v.Fail(std::string("expected \"") + name + "\", got \"" + given + "\"");
}
}  // namespace

void ReadTrainConfig(const JsonView& view, TrainConfig* out) {
  JsonReadArchive a(view);
  Serialize(&a, out);
  ExpectAlgorithm(&a, "masac");
  a.Finish();
}

void ReadTrainConfig(const JsonView& view, MappoTrainConfig* out) {
  JsonReadArchive a(view);
  ExpectAlgorithm(&a, "mappo");
  Serialize(&a, out);
  a.Finish();
}

TrainConfigJson ReadTrainConfigJson(const std::string& path) {
  namespace fs = std::filesystem;
  std::vector<Json> layers;          // the file first, its base last
  std::vector<std::string> names;    // as written (for messages)
  std::vector<fs::path> canonical;   // for cycle detection
  std::string current = path;
  for (;;) {
    // A base's messages name the chain down from the file the user passed:
    //   common/root.json (base of common/mid.json, base of trial.json): /rl/hidden: ...
    std::string label = current;
    for (std::size_t i = names.size(); i-- > 0;) label += (i + 1 == names.size() ? " (base of " : ", base of ") + names[i];
    if (!names.empty()) label += ")";
    std::string text;
    try {
      text = ReadFile(current);
    } catch (const Error& e) {
      if (names.empty()) throw;
      throw Error(label + ": " + e.what());
    }
    Json doc = ParseJsonStrict(text, label);
    const JsonView view(doc, label);
    view.ExpectObject();
    canonical.push_back(fs::weakly_canonical(current));
    names.push_back(current);
    if (!view.Has("base")) {
      layers.push_back(std::move(doc));
      break;
    }
    const std::string base = view["base"].String();
    if (base.empty()) view["base"].Fail("expected the path of a config file, got \"\"");
    const fs::path next = fs::path(base).is_absolute() ? fs::path(base) : (fs::path(current).parent_path() / base).lexically_normal();
    if (fs::is_directory(next)) view["base"].Fail("'" + base + "' is a directory, not a config file (" + next.string() + ")");
    if (!fs::is_regular_file(next)) view["base"].Fail("'" + base + "': no such file (" + next.string() + ")");
    if (std::find(canonical.begin(), canonical.end(), fs::weakly_canonical(next)) != canonical.end()) {
      view["base"].Fail("'" + base + "' is already in this file's chain of bases (a cycle)");
    }
    if (static_cast<int>(layers.size()) >= kMaxConfigBases) {
      view["base"].Fail("more than " + std::to_string(kMaxConfigBases) + " levels of base configs");
    }
    doc.erase("base");
    layers.push_back(std::move(doc));
    current = next.string();
  }
  Json merged = std::move(layers.back());
  for (std::size_t i = layers.size() - 1; i-- > 0;) merged.merge_patch(layers[i]);
  TrainConfigJson out{std::move(merged), path};
  for (std::size_t i = 1; i < names.size(); ++i) out.source += (i == 1 ? " (base " : ", base ") + names[i];
  if (names.size() > 1) out.source += ")";
  return out;
}

}  // namespace detail

namespace {
template <typename Config>
Config ParseTrainConfigText(const std::string& json_text, const std::string& source) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  Config c;
  detail::ReadTrainConfig(detail::JsonView(root, source), &c);
  return c;
}
// The merged JSON of the file and its bases is read as it is (each file parsed once).
template <typename Config>
Config LoadTrainConfigFile(const std::string& path) {
  const detail::TrainConfigJson f = detail::ReadTrainConfigJson(path);
  Config c;
  detail::ReadTrainConfig(detail::JsonView(f.json, f.source), &c);
  return c;
}
}  // namespace

ConfigFile ReadTrainConfigFile(const std::string& path) {
  const detail::TrainConfigJson f = detail::ReadTrainConfigJson(path);
  return ConfigFile{f.json.dump(2) + "\n", f.source};
}

TrainConfig ParseTrainConfig(const std::string& json_text, const std::string& source) {
  return ParseTrainConfigText<TrainConfig>(json_text, source);
}

TrainConfig LoadTrainConfig(const std::string& path) { return LoadTrainConfigFile<TrainConfig>(path); }

std::string TrainConfigToJson(const TrainConfig& c) { return detail::ConfigJson(c).dump(2) + "\n"; }

MappoTrainConfig ParseMappoTrainConfig(const std::string& json_text, const std::string& source) {
  return ParseTrainConfigText<MappoTrainConfig>(json_text, source);
}

MappoTrainConfig LoadMappoTrainConfig(const std::string& path) { return LoadTrainConfigFile<MappoTrainConfig>(path); }

std::string MappoTrainConfigToJson(const MappoTrainConfig& c) {
  detail::Json j = detail::ConfigJson(c);
  j["algorithm"] = "mappo";
  return j.dump(2) + "\n";
}

}  // namespace coopnav
