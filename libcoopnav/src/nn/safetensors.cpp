#include "nn/eigen_config.hpp"  // first: configures Eigen

#include "coopnav/nn/safetensors.hpp"

#include <algorithm>
#include <cstring>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/nn/modules.hpp"
#include "core/json.hpp"

namespace coopnav::nn {
namespace {

static_assert(sizeof(float) == 4, "F32 tensors need a 4-byte float");

// Tensors are stored little-endian; this library targets little-endian machines only.
bool LittleEndian() {
  const std::uint32_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Element sizes of the dtypes the format defines; other names are an error.
int DtypeSize(const std::string& dtype) {
  static const std::pair<const char*, int> kSizes[] = {
      {"BOOL", 1}, {"U8", 1}, {"I8", 1}, {"F8_E5M2", 1}, {"F8_E4M3", 1}, {"I16", 2}, {"U16", 2}, {"F16", 2},
      {"BF16", 2}, {"I32", 4}, {"U32", 4}, {"F32", 4}, {"F64", 8}, {"I64", 8}, {"U64", 8}};
  for (const auto& [name, size] : kSizes) {
    if (dtype == name) return size;
  }
  return 0;
}

std::string ShapeString(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

std::uint64_t NumElements(const std::vector<std::int64_t>& shape) {
  std::uint64_t n = 1;
  for (const std::int64_t d : shape) n *= static_cast<std::uint64_t>(d);
  return n;
}

// A non-negative integer that fits in u64 (JSON floats, negatives and strings are not).
bool ReadU64(const coopnav::detail::Json& v, std::uint64_t* out) {
  if (v.is_number_unsigned()) {
    *out = v.get<std::uint64_t>();
    return true;
  }
  if (v.is_number_integer() && v.get<std::int64_t>() >= 0) {
    *out = static_cast<std::uint64_t>(v.get<std::int64_t>());
    return true;
  }
  return false;
}

struct Entry {
  std::string name;
  std::string dtype;
  std::vector<std::int64_t> shape;
  std::uint64_t begin = 0, end = 0;
};

}  // namespace

std::string EncodeSafetensors(const TensorMap& tensors, const Metadata& metadata) {
  COOPNAV_THROW_UNLESS(LittleEndian(), "safetensors: only little-endian machines are supported");
  coopnav::detail::Json header = coopnav::detail::Json::object();
  if (!metadata.empty()) {
    coopnav::detail::Json meta = coopnav::detail::Json::object();
    for (const auto& [k, v] : metadata) meta[k] = v;
    header["__metadata__"] = meta;
  }
  // std::map iterates in byte-wise name order: the reference writer's order for one dtype.
  std::uint64_t offset = 0;
  for (const auto& [name, t] : tensors) {
    COOPNAV_THROW_UNLESS(name != "__metadata__" && !name.empty(),
                         "safetensors: \"" << name << "\" cannot be a tensor name");
    for (const std::int64_t d : t.shape) {
      COOPNAV_THROW_UNLESS(d >= 0, "safetensors: tensor \"" << name << "\" has a negative dimension");
    }
    COOPNAV_THROW_UNLESS(NumElements(t.shape) == t.data.size(),
                         "safetensors: tensor \"" << name << "\" has shape " << ShapeString(t.shape) << " but "
                                                  << t.data.size() << " values");
    const std::uint64_t bytes = 4 * static_cast<std::uint64_t>(t.data.size());
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  // Pad with spaces so the buffer starts 8-byte aligned, as the reference writer does.
  text.append((8 - (text.size() % 8)) % 8, ' ');
  std::string out(8, '\0');
  const std::uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) out[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  out += text;
  out.reserve(out.size() + offset);
  for (const auto& [name, t] : tensors) {
    out.append(reinterpret_cast<const char*>(t.data.data()), 4 * t.data.size());
  }
  return out;
}

SafetensorsContents DecodeSafetensors(const std::string& bytes, const std::string& source) {
  COOPNAV_THROW_UNLESS(LittleEndian(), source << ": only little-endian machines are supported");
  const std::string where = source + ": safetensors: ";
  COOPNAV_THROW_UNLESS(bytes.size() >= 8, where << "file is " << bytes.size()
                                                << " bytes, too short for the 8-byte header length (rule: header length)");
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[static_cast<std::size_t>(i)]);
  COOPNAV_THROW_UNLESS(n <= kMaxSafetensorsHeaderBytes, where << "header length " << n << " exceeds the limit of "
                                                              << kMaxSafetensorsHeaderBytes
                                                              << " bytes (rule: header size limit)");
  COOPNAV_THROW_UNLESS(n <= bytes.size() - 8, where << "header length " << n << " runs past the end of the "
                                                    << bytes.size() << "-byte file (rule: header within file)");
  COOPNAV_THROW_UNLESS(n >= 1 && bytes[8] == '{', where << "header does not start with '{' (rule: header start)");
  const std::string text = bytes.substr(8, n);
  // Strict parse: duplicate keys are an error (rule: no duplicate keys).
  const coopnav::detail::Json header = coopnav::detail::ParseJsonStrict(text, source + ": safetensors header");
  COOPNAV_THROW_UNLESS(header.is_object(), where << "header is not a JSON object (rule: header object)");

  SafetensorsContents out;
  std::vector<Entry> entries;
  for (const auto& item : header.items()) {
    const std::string& name = item.key();
    const coopnav::detail::Json& v = item.value();
    if (name == "__metadata__") {
      COOPNAV_THROW_UNLESS(v.is_object(), where << "__metadata__ must be an object of strings (rule: metadata)");
      for (const auto& m : v.items()) {
        COOPNAV_THROW_UNLESS(m.value().is_string(), where << "__metadata__ value of \"" << m.key()
                                                          << "\" is not a string (rule: metadata)");
        out.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string tw = where + "tensor \"" + name + "\": ";
    COOPNAV_THROW_UNLESS(v.is_object() && v.size() == 3 && v.contains("dtype") && v.contains("shape") &&
                             v.contains("data_offsets"),
                         tw << "entry must be an object with exactly dtype, shape and data_offsets (rule: tensor entry)");
    Entry e;
    e.name = name;
    COOPNAV_THROW_UNLESS(v["dtype"].is_string(), tw << "dtype is not a string (rule: dtype)");
    e.dtype = v["dtype"].get<std::string>();
    const int elem = DtypeSize(e.dtype);
    COOPNAV_THROW_UNLESS(elem > 0, tw << "unknown dtype \"" << e.dtype << "\" (rule: dtype)");
    COOPNAV_THROW_UNLESS(v["shape"].is_array(), tw << "shape is not a list (rule: shape)");
    // The element count is bounded by the buffer, so overflow is checked against the file size.
    unsigned __int128 count = 1;
    for (const auto& d : v["shape"]) {
      std::uint64_t dim = 0;
      COOPNAV_THROW_UNLESS(ReadU64(d, &dim) && dim <= static_cast<std::uint64_t>(INT64_MAX),
                           tw << "shape " << v["shape"].dump() << " is not a list of non-negative integers (rule: shape)");
      e.shape.push_back(static_cast<std::int64_t>(dim));
      count *= dim;
      if (count > bytes.size()) count = static_cast<unsigned __int128>(bytes.size()) + 1;  // saturate
    }
    const auto& off = v["data_offsets"];
    COOPNAV_THROW_UNLESS(off.is_array() && off.size() == 2 && ReadU64(off[0], &e.begin) && ReadU64(off[1], &e.end),
                         tw << "data_offsets " << off.dump() << " is not [begin, end] of non-negative integers "
                            << "(rule: data_offsets)");
    COOPNAV_THROW_UNLESS(e.begin <= e.end, tw << "data_offsets [" << e.begin << ", " << e.end
                                              << "] end before they begin (rule: data_offsets)");
    const unsigned __int128 need = count * static_cast<unsigned>(elem);
    COOPNAV_THROW_UNLESS(need == e.end - e.begin,
                         tw << "data_offsets [" << e.begin << ", " << e.end << "] hold " << e.end - e.begin
                            << " bytes but dtype " << e.dtype << " and shape " << ShapeString(e.shape)
                            << " need " << static_cast<std::uint64_t>(need) << " (rule: size matches dtype and shape)");
    entries.push_back(std::move(e));
  }
  // The tensors must tile the buffer: sorted by offset, each begins where the previous ended.
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.begin != b.begin ? a.begin < b.begin : a.end < b.end; });
  std::uint64_t covered = 0;
  std::string previous = "the start of the buffer";
  for (const Entry& e : entries) {
    COOPNAV_THROW_UNLESS(e.begin <= covered, where << "gap of " << e.begin - covered << " bytes between " << previous
                                                   << " and tensor \"" << e.name << "\" (rule: no gaps)");
    COOPNAV_THROW_UNLESS(e.begin >= covered, where << "tensor \"" << e.name << "\" overlaps " << previous
                                                   << " (rule: no overlaps)");
    covered = e.end;
    previous = "tensor \"" + e.name + "\"";
  }
  const std::uint64_t buffer = bytes.size() - 8 - n;
  COOPNAV_THROW_UNLESS(covered == buffer, where << "the tensors cover " << covered << " bytes but the buffer after the "
                                                << "header is " << buffer << " bytes (rule: exact file length)");

  const char* base = bytes.data() + 8 + n;
  for (const Entry& e : entries) {
    COOPNAV_THROW_UNLESS(e.dtype == "F32", where << "tensor \"" << e.name << "\" has dtype " << e.dtype
                                                 << "; libcoopnav reads F32 tensors only");
    Tensor t;
    t.shape = e.shape;
    t.data.resize((e.end - e.begin) / 4);
    if (!t.data.empty()) std::memcpy(t.data.data(), base + e.begin, e.end - e.begin);
    out.tensors[e.name] = std::move(t);
  }
  return out;
}

void SaveSafetensors(const std::string& path, const TensorMap& tensors, const Metadata& metadata) {
  WriteFileAtomic(path, EncodeSafetensors(tensors, metadata));
}

SafetensorsContents LoadSafetensors(const std::string& path) {
  // The header limit bounds the header; the buffer is bounded only by what a checkpoint can
  // reasonably be (4 GiB), checked before allocating.
  return DecodeSafetensors(ReadFile(path, std::size_t{4} << 30), path);
}

TensorMap ModuleTensors(const Module& module, const std::string& prefix) {
  TensorMap out;
  for (const auto& p : module.NamedParameters()) {
    const Matrix& v = p.parameter->value;
    Tensor t;
    t.shape = p.parameter->shape;
    t.data.assign(v.data(), v.data() + v.size());
    COOPNAV_THROW_UNLESS(out.emplace(prefix + p.name, std::move(t)).second,
                         "nn::ModuleTensors: parameter name \"" << prefix << p.name << "\" appears twice");
  }
  return out;
}

void AssignModuleTensors(const TensorMap& tensors, const std::string& prefix, const std::string& source,
                         Module* module) {
  auto params = module->NamedParameters();
  std::size_t matched = 0;
  // Check every name and shape before writing anything, so a refused checkpoint leaves the
  // network as it was.
  for (const auto& p : params) {
    const auto it = tensors.find(prefix + p.name);
    COOPNAV_THROW_UNLESS(it != tensors.end(), source << ": checkpoint has no tensor \"" << prefix << p.name
                                                     << "\" that the network needs");
    COOPNAV_THROW_UNLESS(it->second.shape == p.parameter->shape,
                         source << ": tensor \"" << prefix << p.name << "\" has shape " << ShapeString(it->second.shape)
                                << " but the network's parameter has shape " << ShapeString(p.parameter->shape));
    COOPNAV_DEMAND(static_cast<Index>(it->second.data.size()) == p.parameter->value.size());
    ++matched;
  }
  std::size_t under_prefix = 0;
  std::string extra;
  for (const auto& [name, t] : tensors) {
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    ++under_prefix;
    const std::string& tensor_name = name;  // clang < 16 cannot capture a structured binding
    const bool known = std::any_of(params.begin(), params.end(),
                                   [&](const NamedParameter& p) { return prefix + p.name == tensor_name; });
    if (!known && extra.empty()) extra = name;
  }
  COOPNAV_THROW_UNLESS(under_prefix == matched, source << ": checkpoint tensor \"" << extra
                                                       << "\" is not a parameter of the network");
  for (auto& p : params) {
    const Tensor& t = tensors.at(prefix + p.name);
    std::copy(t.data.begin(), t.data.end(), p.parameter->value.data());
    p.parameter->MarkChanged();
    p.parameter->grad.setZero(p.parameter->value.rows(), p.parameter->value.cols());
  }
}

void SaveModule(const std::string& path, const Module& module, const Metadata& metadata) {
  SaveSafetensors(path, ModuleTensors(module), metadata);
}

void LoadModule(const std::string& path, Module* module) {
  AssignModuleTensors(LoadSafetensors(path).tensors, "", path, module);
}

std::uint64_t HashParameters(const Module& module) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&h](const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 0x100000001b3ULL;
    }
  };
  for (const auto& p : module.NamedParameters()) {
    mix(p.name.data(), p.name.size() + 1);  // with the terminating NUL, so names cannot run together
    for (const std::int64_t d : p.parameter->shape) mix(&d, sizeof d);
    mix(p.parameter->value.data(), sizeof(float) * static_cast<std::size_t>(p.parameter->value.size()));
  }
  return h;
}

}  // namespace coopnav::nn
