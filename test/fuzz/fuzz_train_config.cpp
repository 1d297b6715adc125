// libFuzzer target: the training-config loader (every module's config section).
#include "coopnav/train/config.hpp"
#include "core/json.hpp"
#include "fuzz_common.hpp"

namespace {

void ParseAndRoundTrip(const std::string& text) {
  COOPNAV_FUZZ_GUARD({
    const coopnav::TrainConfig config = coopnav::ParseTrainConfig(text, "fuzz.json");
    // What is accepted must round-trip through the resolved-config writer.
    const coopnav::TrainConfig again = coopnav::ParseTrainConfig(coopnav::TrainConfigToJson(config), "resolved.json");
    if (again.episodes != config.episodes || again.seed != config.seed) std::abort();
  })
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ParseAndRoundTrip(text);
  // The trial configs (seeds) are merge patches on a "base" file, which ReadTrainConfigFile
  // resolves from disk and ParseTrainConfig refuses as an unknown key. Without the key, such an
  // input still reaches the sections it sets.
  COOPNAV_FUZZ_GUARD({
    coopnav::detail::Json doc = coopnav::detail::ParseJsonStrict(text, "fuzz.json");
    if (doc.is_object() && doc.erase("base") == 1) ParseAndRoundTrip(doc.dump());
  })
  return 0;
}
