// Checkpoints in the safetensors format (https://github.com/huggingface/safetensors):
//   8 bytes  little-endian u64 N, the header length
//   N bytes  JSON header starting with '{', possibly padded with trailing spaces:
//            {"__metadata__": {"k": "v", ...},
//             "name": {"dtype": "F32", "shape": [d0, d1, ...], "data_offsets": [begin, end]}, ...}
//   rest     the byte buffer; offsets are relative to its start and tile it exactly
// The writer stores F32 tensors in sorted-name order (like the reference writer) and pads the
// header to a multiple of 8 bytes. The reader enforces every rule of the format and names the
// rule a bad file breaks; it reads F32 tensors only.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace coopnav::nn {

class Module;

// A dense row-major F32 tensor.
struct Tensor {
  std::vector<std::int64_t> shape;
  std::vector<float> data;  // prod(shape) values
};

using TensorMap = std::map<std::string, Tensor>;
using Metadata = std::map<std::string, std::string>;

struct SafetensorsContents {
  TensorMap tensors;
  Metadata metadata;
};

// The reference implementation's limit on the header length.
inline constexpr std::uint64_t kMaxSafetensorsHeaderBytes = 100'000'000;

std::string EncodeSafetensors(const TensorMap& tensors, const Metadata& metadata = {});
// `source` (usually the path) starts every error message.
SafetensorsContents DecodeSafetensors(const std::string& bytes, const std::string& source);

// Written atomically (coopnav::WriteFileAtomic).
void SaveSafetensors(const std::string& path, const TensorMap& tensors, const Metadata& metadata = {});
SafetensorsContents LoadSafetensors(const std::string& path);

// A module's parameters as tensors named "<prefix><parameter name>", in PyTorch's shapes.
TensorMap ModuleTensors(const Module& module, const std::string& prefix = "");
// Copies the tensors named "<prefix><parameter name>" into the module's parameters. Throws,
// changing nothing, unless every parameter is present with its exact shape and no other tensor
// under `prefix` is left over. `source` names the file in messages.
void AssignModuleTensors(const TensorMap& tensors, const std::string& prefix, const std::string& source,
                         Module* module);

// A whole module as one file (names exactly the module's parameter names).
void SaveModule(const std::string& path, const Module& module, const Metadata& metadata = {});
void LoadModule(const std::string& path, Module* module);

// FNV-1a (64 bit) over the parameters in registry order: names, shapes and value bytes. Equal
// hashes mean bit-identical networks (for determinism tests).
std::uint64_t HashParameters(const Module& module);

}  // namespace coopnav::nn
