#include "train/checkpoint.hpp"
#include "train/run_directory.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav::detail {
namespace fs = std::filesystem;

std::uint64_t Fnv1a(const std::string& bytes, std::uint64_t h) { return Fnv1a(bytes.data(), bytes.size(), h); }

std::string Hex(std::uint64_t x) {
  std::ostringstream s;
  s << std::hex << x;
  return s.str();
}

Json RngJson(const Rng& rng) {
  Json a = Json::array();
  for (std::uint64_t w : rng.state()) a.push_back(Hex(w));
  return a;
}

Rng::State RngFromJson(const JsonView& v) {
  v.ExpectArray();
  if (v.Size() != 4) v.Fail("expected 4 hex words");
  Rng::State s{};
  for (std::size_t k = 0; k < 4; ++k) s[k] = std::stoull(v[k].String(), nullptr, 16);
  return s;
}

void RequireFinite(const nn::TensorMap& tensors, const std::string& run_dir, const char* what, int episode) {
  for (const auto& [tensor_name, tensor] : tensors) {
    for (float v : tensor.data) {
      COOPNAV_THROW_UNLESS(std::isfinite(v), run_dir << ": refusing to " << what << " episode " << episode << ": tensor "
                                                     << tensor_name << " holds a non-finite value");
    }
  }
}

std::string WriteCheckpoint(const std::string& run_dir, int episode,
                            const std::vector<std::pair<std::string, std::string>>& files, const Json& state) {
  // Never write into a directory LATEST may name: a second save at the same episode (e.g. right
  // after a resume) goes to checkpoint-<episode>_<k>, so a kill mid-save leaves the old one whole.
  std::string name = "checkpoint-" + std::to_string(episode);
  for (int k = 2; fs::exists(run_dir + "/" + name); ++k) name = "checkpoint-" + std::to_string(episode) + "_" + std::to_string(k);
  const std::string dir = run_dir + "/" + name;
  fs::create_directories(dir);
  for (const auto& [file, bytes] : files) WriteFileAtomic(dir + "/" + file, bytes);
  const std::string body = state.dump(2);
  // The checksum covers the state itself, so a torn or edited state.json is refused.
  const Json wrapped = {{"state", state}, {"state_fnv1a", Hex(Fnv1a(body))}};
  WriteFileAtomic(dir + "/state.json", wrapped.dump(2) + "\n");
  WriteFileAtomic(RunDirectory(run_dir).latest(), name + "\n");
  // Older checkpoints are removed only after LATEST names the new one.
  for (const auto& entry : fs::directory_iterator(run_dir)) {
    const std::string f = entry.path().filename().string();
    if (entry.is_directory() && f.rfind("checkpoint-", 0) == 0 && f != name) fs::remove_all(entry.path());
  }
  return name;
}

std::pair<std::string, Json> ReadLatestCheckpoint(const std::string& run_dir) {
  const std::string latest_path = RunDirectory(run_dir).latest();
  COOPNAV_THROW_UNLESS(fs::exists(latest_path), run_dir << ": no checkpoint to resume from (LATEST is missing)");
  std::string name = ReadFile(latest_path, 4096);
  while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
  COOPNAV_THROW_UNLESS(name.rfind("checkpoint-", 0) == 0 && name.find('/') == std::string::npos,
                       latest_path << ": not a checkpoint name: \"" << name << "\"");
  const std::string dir = run_dir + "/" + name;
  const std::string state_path = dir + "/state.json";
  const Json wrapped = ParseJsonStrict(ReadFile(state_path), state_path);
  const JsonView root(wrapped, state_path);
  root.ExpectOnlyKeys({"state", "state_fnv1a"});
  const Json& state = root["state"].json();
  COOPNAV_THROW_UNLESS(Hex(Fnv1a(state.dump(2))) == root["state_fnv1a"].String(),
                       state_path << ": checksum mismatch (the file is corrupt or was edited)");
  return {dir, state};
}

std::string ReadCheckedFile(const std::string& dir, const std::string& file, const JsonView& state, const char* key,
                            std::size_t max_bytes) {
  const std::string bytes = ReadFile(dir + "/" + file, max_bytes);
  COOPNAV_THROW_UNLESS(Hex(Fnv1a(bytes)) == state[key].String(), dir << "/" << file << ": checksum mismatch with state.json");
  return bytes;
}

}  // namespace coopnav::detail
