#include <catch2/catch.hpp>

#include <cstdio>
#include <cstring>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/safetensors.hpp"

using namespace coopnav::nn;
using coopnav::Rng;

namespace {

// A safetensors file assembled by hand, independently of the library's writer.
std::string MakeFile(const std::string& header, const std::string& buffer, std::uint64_t length_field) {
  std::string out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((length_field >> (8 * i)) & 0xff));
  return out + header + buffer;
}
std::string MakeFile(const std::string& header, const std::string& buffer) {
  return MakeFile(header, buffer, header.size());
}

// Little-endian bytes of floats, spelled out.
std::string FloatBytes(std::initializer_list<float> values) {
  std::string out;
  for (const float v : values) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
  }
  return out;
}

std::string Entry(const std::string& name, const std::string& shape, std::uint64_t begin, std::uint64_t end,
                  const std::string& dtype = "F32") {
  return "\"" + name + "\":{\"dtype\":\"" + dtype + "\",\"shape\":" + shape + ",\"data_offsets\":[" +
         std::to_string(begin) + "," + std::to_string(end) + "]}";
}

void RequireRejected(const std::string& bytes, const std::string& rule) {
  REQUIRE_THROWS_WITH(DecodeSafetensors(bytes, "bad.safetensors"),
                      Catch::Contains("bad.safetensors") && Catch::Contains(rule));
}

}  // namespace

TEST_CASE("safetensors round trip keeps names, shapes, values and metadata", "[nn][safetensors]") {
  TensorMap tensors;
  tensors["b.weight"] = {{2, 3}, {1, 2, 3, 4, 5, 6}};
  tensors["a"] = {{3}, {-1.5f, 0.0f, 1e-30f}};
  tensors["scalar"] = {{}, {42.0f}};
  tensors["empty"] = {{0, 4}, {}};
  const Metadata metadata = {{"format", "pt"}, {"step", "12"}};
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/nn_roundtrip.safetensors";
  SaveSafetensors(path, tensors, metadata);
  const SafetensorsContents loaded = LoadSafetensors(path);
  CHECK(loaded.metadata == metadata);
  REQUIRE(loaded.tensors.size() == tensors.size());
  for (const auto& [name, t] : tensors) {
    INFO(name);
    CHECK(loaded.tensors.at(name).shape == t.shape);
    CHECK(loaded.tensors.at(name).data == t.data);
  }
  // Header padded to 8 bytes, tensors laid out in sorted-name order.
  const std::string bytes = coopnav::ReadFile(path);
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[static_cast<std::size_t>(i)]);
  CHECK(n % 8 == 0);
  CHECK(bytes.substr(8 + n, 12) == FloatBytes({-1.5f, 0.0f, 1e-30f}));
  std::remove(path.c_str());
}

TEST_CASE("safetensors written by an independent writer loads", "[nn][safetensors]") {
  // Offsets not in name order, metadata last, header padded with spaces: all legal.
  const std::string header = "{" + Entry("z.bias", "[2]", 0, 8) + "," + Entry("a.weight", "[2,1]", 8, 16) +
                             ",\"__metadata__\":{\"format\":\"pt\"}}    ";
  const std::string bytes = MakeFile(header, FloatBytes({0.5f, -0.25f, 3.0f, 1.0f}));
  const SafetensorsContents c = DecodeSafetensors(bytes, "peer.safetensors");
  CHECK(c.metadata.at("format") == "pt");
  CHECK(c.tensors.at("z.bias").shape == std::vector<std::int64_t>{2});
  CHECK(c.tensors.at("z.bias").data == std::vector<float>{0.5f, -0.25f});
  CHECK(c.tensors.at("a.weight").shape == std::vector<std::int64_t>{2, 1});
  CHECK(c.tensors.at("a.weight").data == std::vector<float>{3.0f, 1.0f});
  // An empty file in the format: "{}" and no buffer.
  CHECK(DecodeSafetensors(MakeFile("{}", ""), "empty").tensors.empty());
}

TEST_CASE("safetensors loader enforces each rule of the format", "[nn][safetensors]") {
  const std::string one = Entry("t", "[2]", 0, 8);
  const std::string data = FloatBytes({1.0f, 2.0f});
  SECTION("header length field present") { RequireRejected(std::string("\x02\0\0", 3), "rule: header length"); }
  SECTION("header size limit") {
    RequireRejected(MakeFile("{}", "", kMaxSafetensorsHeaderBytes + 1), "rule: header size limit");
  }
  SECTION("header within the file") { RequireRejected(MakeFile("{}", "", 1000), "rule: header within file"); }
  SECTION("header starts with {") { RequireRejected(MakeFile(" {" + one + "}", data), "rule: header start"); }
  SECTION("header is JSON") { RequireRejected(MakeFile("{" + one, data), "invalid JSON"); }
  SECTION("no duplicate keys") { RequireRejected(MakeFile("{" + one + "," + one + "}", data + data), "duplicate key"); }
  SECTION("metadata is a string map") {
    RequireRejected(MakeFile("{\"__metadata__\":{\"a\":1}," + one + "}", data), "rule: metadata");
  }
  SECTION("tensor entry has exactly its three fields") {
    RequireRejected(MakeFile("{\"t\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8],\"x\":1}}", data),
                    "rule: tensor entry");
    RequireRejected(MakeFile("{\"t\":{\"dtype\":\"F32\",\"shape\":[2]}}", data), "rule: tensor entry");
  }
  SECTION("dtype known") { RequireRejected(MakeFile("{" + Entry("t", "[2]", 0, 8, "F31") + "}", data), "rule: dtype"); }
  SECTION("shape non-negative integers") {
    RequireRejected(MakeFile("{" + Entry("t", "[-2]", 0, 8) + "}", data), "rule: shape");
    RequireRejected(MakeFile("{" + Entry("t", "[2.0]", 0, 8) + "}", data), "rule: shape");
  }
  SECTION("data_offsets ordered pair") {
    RequireRejected(MakeFile("{" + Entry("t", "[2]", 8, 0) + "}", data), "rule: data_offsets");
    RequireRejected(MakeFile("{\"t\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0]}}", data),
                    "rule: data_offsets");
  }
  SECTION("size matches dtype and shape") {
    RequireRejected(MakeFile("{" + Entry("t", "[3]", 0, 8) + "}", data), "rule: size matches dtype and shape");
    // Huge shapes cannot overflow their way to a match.
    RequireRejected(MakeFile("{" + Entry("t", "[4611686018427387904,4]", 0, 8) + "}", data),
                    "rule: size matches dtype and shape");
  }
  SECTION("no gaps") {
    RequireRejected(MakeFile("{" + Entry("t", "[2]", 4, 12) + "}", data + "1234"), "rule: no gaps");
    RequireRejected(MakeFile("{" + Entry("a", "[1]", 0, 4) + "," + Entry("b", "[1]", 8, 12) + "}", data + "1234"),
                    "rule: no gaps");
  }
  SECTION("no overlaps") {
    RequireRejected(MakeFile("{" + Entry("a", "[2]", 0, 8) + "," + Entry("b", "[1]", 4, 8) + "}", data),
                    "rule: no overlaps");
  }
  SECTION("exact file length") {
    RequireRejected(MakeFile("{" + one + "}", data + "x"), "rule: exact file length");
    RequireRejected(MakeFile("{" + Entry("t", "[2]", 0, 8) + "}", data.substr(0, 7)), "rule: exact file length");
  }
  SECTION("only F32 is read") {
    RequireRejected(MakeFile("{" + Entry("t", "[1]", 0, 8, "F64") + "}", data), "F32 tensors only");
  }
}

TEST_CASE("A module saves and loads by name and refuses a checkpoint that differs", "[nn][safetensors]") {
  Rng rng(41);
  MoeActorConfig config;
  config.hidden = 16;
  MoeActor actor(config, rng);
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/nn_actor.safetensors";
  SaveModule(path, actor, {{"kind", "moe_actor"}});
  MoeActor other(config, rng);
  REQUIRE(HashParameters(other) != HashParameters(actor));
  LoadModule(path, &other);
  CHECK(HashParameters(other) == HashParameters(actor));

  const SafetensorsContents c = LoadSafetensors(path);
  CHECK(c.tensors.at("lstm.bias_hh_l0").shape == std::vector<std::int64_t>{64});
  CHECK(c.tensors.at("experts.2.log_sigma.weight").shape == std::vector<std::int64_t>{3, 16});

  const std::uint64_t before = HashParameters(other);
  TensorMap missing = c.tensors;
  missing.erase("fc.bias");
  REQUIRE_THROWS_WITH(AssignModuleTensors(missing, "", "ckpt", &other), Catch::Contains("no tensor \"fc.bias\""));
  TensorMap extra = c.tensors;
  extra["fc.extra"] = {{1}, {0.0f}};
  REQUIRE_THROWS_WITH(AssignModuleTensors(extra, "", "ckpt", &other), Catch::Contains("\"fc.extra\" is not a parameter"));
  TensorMap reshaped = c.tensors;
  reshaped["proj.weight"].shape = {33, 16};  // same count, transposed layout
  REQUIRE_THROWS_WITH(AssignModuleTensors(reshaped, "", "ckpt", &other), Catch::Contains("shape [33, 16]"));
  CHECK(HashParameters(other) == before);  // a refused checkpoint changes nothing

  MoeActorConfig single = config;
  single.use_moe = false;
  MoeActor head(single, rng);
  REQUIRE_THROWS_AS(LoadModule(path, &head), coopnav::Error);
  std::remove(path.c_str());
}

// Leaves a default-shape actor checkpoint and a reference forward pass in the build directory,
// for `bench/torch_peer.py --check-checkpoint BUILD_DIR`, which loads the checkpoint into the
// equivalent torch module with strict name checking and compares the outputs.
TEST_CASE("A default actor checkpoint and its reference outputs are written for the torch check", "[nn][safetensors]") {
  Rng rng(42);
  MoeActorConfig config;
  MoeActor actor(config, rng);
  const std::string dir = COOPNAV_BINARY_DIR;
  SaveModule(dir + "/nn_moe_actor.safetensors", actor, {{"kind", "moe_actor"}});
  const Index batch = 3;
  Matrix window(batch * config.window, config.obs_dim), omega(batch, config.omega_dim);
  for (Index i = 0; i < window.size(); ++i) window.data()[i] = static_cast<float>(rng.Uniform(-1.0, 1.0));
  for (Index i = 0; i < omega.size(); ++i) omega.data()[i] = static_cast<float>(rng.Uniform(0.0, 1.0));
  ActorWorkspace ws;
  actor.Infer(window, omega, &ws);
  auto tensor = [](const Matrix& m, std::vector<std::int64_t> shape) {
    return Tensor{std::move(shape), std::vector<float>(m.data(), m.data() + m.size())};
  };
  TensorMap reference;
  reference["window"] = tensor(window, {batch, config.window, config.obs_dim});
  reference["omega"] = tensor(omega, {batch, config.omega_dim});
  reference["mu"] = tensor(ws.mu, {batch, config.action_dim});
  reference["log_sigma"] = tensor(ws.log_sigma, {batch, config.action_dim});
  reference["gate"] = tensor(ws.gate, {batch, config.num_experts});
  SaveSafetensors(dir + "/nn_moe_actor_reference.safetensors", reference);
  CHECK(LoadSafetensors(dir + "/nn_moe_actor.safetensors").tensors.size() == actor.NamedParameters().size());
}
