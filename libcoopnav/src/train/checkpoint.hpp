// The checkpoint layout both trainers share (MASAC: train/trainer.cpp, MAPPO:
// train/mappo_trainer.cpp; docs/training.md, "The run directory"):
//   checkpoint-<episode>/ (checkpoint-<episode>_<k>/ for a second save at the same episode) with
//   the trainer's tensor files and state.json = {"state": {...}, "state_fnv1a": FNV-1a of the
//   state's dump}; LATEST names the newest complete checkpoint. Every file is written atomically,
//   the directory is complete before LATEST names it, and older checkpoints are removed after.
// The run directory's other files and the logs' cut-back on resume: train/run_directory.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "core/json.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav::detail {

std::uint64_t Fnv1a(const std::string& bytes, std::uint64_t h = kFnv1aBasis);
std::string Hex(std::uint64_t x);

// An RNG state as 4 hex words, and back (throws naming the JSON pointer).
Json RngJson(const Rng& rng);
Rng::State RngFromJson(const JsonView& v);

// Refuses to write a network holding a non-finite value, naming the tensor: what is on disk
// stays a policy that can be flown (`what`: "checkpoint", ...).
void RequireFinite(const nn::TensorMap& tensors, const std::string& run_dir, const char* what, int episode);

// Writes checkpoint-<episode>[_k]/ under `run_dir` with `files` (file name, bytes) and
// state.json wrapping `state` with its checksum, then LATEST, then removes older checkpoints.
// Returns the checkpoint's directory name (what LATEST holds).
std::string WriteCheckpoint(const std::string& run_dir, int episode,
                            const std::vector<std::pair<std::string, std::string>>& files, const Json& state);

// Reads LATEST and checks the state checksum; returns the checkpoint directory and its state.
std::pair<std::string, Json> ReadLatestCheckpoint(const std::string& run_dir);

// The bytes of `dir`/`file`, checked against the hex FNV-1a the state holds under `key`.
std::string ReadCheckedFile(const std::string& dir, const std::string& file, const JsonView& state, const char* key,
                            std::size_t max_bytes);

}  // namespace coopnav::detail
