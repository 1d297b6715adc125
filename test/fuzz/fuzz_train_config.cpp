// libFuzzer target: the training-config loader (every module's config section).
#include "coopnav/train/config.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  COOPNAV_FUZZ_GUARD({
    const coopnav::TrainConfig config = coopnav::ParseTrainConfig(text, "fuzz.json");
    // What is accepted must round-trip through the resolved-config writer.
    const coopnav::TrainConfig again = coopnav::ParseTrainConfig(coopnav::TrainConfigToJson(config), "resolved.json");
    if (again.episodes != config.episodes || again.seed != config.seed) std::abort();
  })
  return 0;
}
