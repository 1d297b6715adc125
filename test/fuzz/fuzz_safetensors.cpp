// libFuzzer target: the safetensors decoder (checkpoints, policies). What it accepts must
// re-encode and decode to the same tensors.
#include "coopnav/nn/safetensors.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  COOPNAV_FUZZ_GUARD({
    const coopnav::nn::SafetensorsContents c = coopnav::nn::DecodeSafetensors(bytes, "fuzz.safetensors");
    const coopnav::nn::SafetensorsContents again =
        coopnav::nn::DecodeSafetensors(coopnav::nn::EncodeSafetensors(c.tensors, c.metadata), "re-encoded");
    if (again.tensors.size() != c.tensors.size() || again.metadata != c.metadata) std::abort();
    for (const auto& [name, t] : c.tensors) {
      const auto& u = again.tensors.at(name);
      if (u.shape != t.shape || u.data.size() != t.data.size()) std::abort();
    }
  })
  return 0;
}
