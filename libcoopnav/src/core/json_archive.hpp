// One field list per config struct, read, written and validated by the archives here (after
// Drake's Serialize(Archive*) + yaml_read_archive). Each struct has, beside its module's section
// readers (src/<module>/config_json.hpp), one template
//   template <typename Archive> void Serialize(Archive* a, SimConfig* c) {
//     a->Visit("dt", &c->dt, 1e-4, 1.0, "s, control step");
//     a->VisitSection("uav", &c->uav, "the UAV model");
//   }
// that names each field once with its bounds and a one-line doc; the struct's member initialiser
// is the default. JsonReadArchive reads a JSON object over the struct (missing keys keep their
// values; wrong types, out-of-range values and unknown keys throw naming the file and the JSON
// pointer, as FieldReader does); JsonWriteArchive writes every field. Cross-field rules are
// a->Rule(...) calls, run by the reader after the whole object was read.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/error.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

// A generous upper bound for coefficients and weights: catches typos like 1e30.
inline constexpr double kBigCoefficient = 1e6;

// The JSON strings of an enum field, in the order the messages list them.
template <typename E>
using EnumNames = std::vector<std::pair<const char*, E>>;

// Checks one element of a string list (throws coopnav::Error; the reader adds its pointer).
using StringCheck = void (*)(const std::string&);

class JsonReadArchive {
 public:
  explicit JsonReadArchive(const JsonView& view) : view_(view), reader_(view) {}

  void Visit(const char* name, double* v, double lo, double hi, const char* /*doc*/) { reader_.Number(name, v, lo, hi); }
  void Visit(const char* name, float* v, double lo, double hi, const char* /*doc*/) { reader_.Number(name, v, lo, hi); }
  void Visit(const char* name, int* v, std::int64_t lo, std::int64_t hi, const char* /*doc*/) {
    reader_.Integer(name, v, lo, hi);
  }
  void Visit(const char* name, std::uint64_t* v, std::int64_t lo, std::int64_t hi, const char* /*doc*/) {
    if (reader_.Has(name)) *v = static_cast<std::uint64_t>(view_[name].IntegerIn(lo, hi));
  }
  void Visit(const char* name, bool* v, const char* /*doc*/) { reader_.Bool(name, v); }
  template <typename E>
  void VisitEnum(const char* name, E* v, const EnumNames<E>& names, const char* /*doc*/) {
    if (!reader_.Has(name)) return;
    std::vector<std::string> options;
    for (const auto& n : names) options.emplace_back(n.first);
    const std::string s = view_[name].StringOneOf(options);
    for (const auto& n : names)
      if (s == n.first) *v = n.second;
  }
  // A list of strings; `if_empty` (when given) is the message for an empty list, `check` tests
  // each element once the whole list has been read.
  void VisitList(const char* name, std::vector<std::string>* v, const char* /*doc*/, const char* if_empty = nullptr,
                 StringCheck check = nullptr) {
    if (!reader_.Has(name)) return;
    const JsonView list = view_[name];
    list.ExpectArray();
    v->clear();
    for (std::size_t i = 0; i < list.Size(); ++i) v->push_back(list[i].String());
    if (if_empty != nullptr && v->empty()) list.Fail(if_empty);
    if (check == nullptr) return;
    for (std::size_t i = 0; i < v->size(); ++i) {
      try {
        check((*v)[i]);
      } catch (const Error& e) {
        list[i].Fail(e.what());
      }
    }
  }
  template <typename T>
  void VisitSection(const char* name, T* section, const char* /*doc*/) {
    if (reader_.Has(name)) Read(view_[name], section);
  }
  // An optional section: absent = off. Present, it is read over the section it has (or over
  // the section's defaults when it had none); null switches it off (as a merge patch removes it).
  template <typename T>
  void VisitOptional(const char* name, std::optional<T>* section, const char* /*doc*/) {
    if (!reader_.Has(name)) return;
    const JsonView v = view_[name];
    if (v.json().is_null()) {
      section->reset();
      return;
    }
    if (!section->has_value()) section->emplace();
    Read(v, &**section);
  }
  // A named preset: when the key is present, *out becomes the named value before the keys
  // visited after it are read over it. Visit it first.
  template <typename T>
  void VisitPreset(const char* name, T* out, const std::vector<std::pair<std::string, T>>& presets,
                   const char* /*doc*/) {
    if (!reader_.Has(name)) return;
    std::vector<std::string> options;
    for (const auto& p : presets) options.push_back(p.first);
    const std::string chosen = view_[name].StringOneOf(options);
    for (const auto& p : presets)
      if (p.first == chosen) *out = p.second;
  }
  // A key that is accepted and not read (free text such as "description").
  void Ignore(const char* name, const char* /*doc*/) { reader_.Has(name); }
  // A rule over several fields, checked after the object's keys (it receives the object's view).
  void Rule(std::function<void(const JsonView&)> rule) { rules_.push_back(std::move(rule)); }

  // Marks `name` as known; true if present (for the few keys a file reader handles itself).
  bool Has(const char* name) { return reader_.Has(name); }
  const JsonView& view() const { return view_; }
  // Rejects the keys nobody asked for, then checks the rules.
  void Finish() {
    reader_.Finish();
    for (const auto& rule : rules_) rule(view_);
  }

  // Reads the object `view` over *out.
  template <typename T>
  static void Read(const JsonView& view, T* out) {
    JsonReadArchive a(view);
    Serialize(&a, out);
    a.Finish();
  }

 private:
  JsonView view_;
  FieldReader reader_;
  std::vector<std::function<void(const JsonView&)>> rules_;
};

class JsonWriteArchive {
 public:
  template <typename T>
  void Visit(const char* name, T* v, double /*lo*/, double /*hi*/, const char* /*doc*/) { json_[name] = *v; }
  void Visit(const char* name, bool* v, const char* /*doc*/) { json_[name] = *v; }
  template <typename E>
  void VisitEnum(const char* name, E* v, const EnumNames<E>& names, const char* /*doc*/) {
    for (const auto& n : names)
      if (*v == n.second) json_[name] = n.first;
  }
  void VisitList(const char* name, std::vector<std::string>* v, const char* /*doc*/, const char* = nullptr,
                 StringCheck = nullptr) {
    json_[name] = *v;
  }
  template <typename T>
  void VisitSection(const char* name, T* section, const char* /*doc*/) { json_[name] = Write(*section); }
  // An absent optional section is not written (absent = off when read back).
  template <typename T>
  void VisitOptional(const char* name, std::optional<T>* section, const char* /*doc*/) {
    if (section->has_value()) json_[name] = Write(**section);
  }
  // The resolved config is written, never the preset's name.
  template <typename T>
  void VisitPreset(const char* /*name*/, T* /*out*/, const std::vector<std::pair<std::string, T>>& /*presets*/,
                   const char* /*doc*/) {}
  void Ignore(const char* /*name*/, const char* /*doc*/) {}
  template <typename F>
  void Rule(F&& /*rule*/) {}

  // Every field of `config` (a copy: Serialize takes its struct by pointer for both directions).
  template <typename T>
  static Json Write(T config) {
    JsonWriteArchive a;
    Serialize(&a, &config);
    return std::move(a.json_);
  }

 private:
  Json json_ = Json::object();
};

// Checks a struct built in code against its field list with the reader's own checks
// (JsonView::NumberIn / IntegerIn, so the same words): every number finite and within its
// bounds, a float against the bounds as floats. For flat lists of numbers and switches (the
// learners' configs); cross-field rules are the struct's Validate()'s. Throws naming `where` and
// the field's pointer, e.g.
//   MasacConfig: /window: expected an integer in [1, 1024], got 0
class FieldCheckArchive {
 public:
  explicit FieldCheckArchive(std::string where) : where_(std::move(where)) {}

  void Visit(const char* name, double* v, double lo, double hi, const char* /*doc*/) { View(name, *v).NumberIn(lo, hi); }
  void Visit(const char* name, float* v, double lo, double hi, const char* /*doc*/) {
    View(name, *v).NumberIn(static_cast<float>(lo), static_cast<float>(hi));
  }
  template <typename I>
  void Visit(const char* name, I* v, std::int64_t lo, std::int64_t hi, const char* /*doc*/) {
    View(name, *v).IntegerIn(lo, hi);
  }
  void Visit(const char* /*name*/, bool* /*v*/, const char* /*doc*/) {}
  template <typename E>
  void VisitEnum(const char* /*name*/, E* /*v*/, const EnumNames<E>& /*names*/, const char* /*doc*/) {}
  void Ignore(const char* /*name*/, const char* /*doc*/) {}
  template <typename F>
  void Rule(F&& /*rule*/) {}

 private:
  // The value as the reader would see it, at its pointer.
  template <typename T>
  JsonView View(const char* name, T v) {
    value_ = v;
    return JsonView(value_, where_, std::string("/") + name);
  }

  std::string where_;
  Json value_;
};

// CheckFields(config, where): FieldCheckArchive over `config`'s field list.
template <typename T>
void CheckFields(const T& config, const std::string& where) {
  FieldCheckArchive a(where);
  T copy = config;  // Serialize takes its struct by pointer for every archive
  Serialize(&a, &copy);
}

// The reader and writer every module's config code uses.
template <typename T>
void ReadConfig(const JsonView& view, T* out) {
  JsonReadArchive::Read(view, out);
}
template <typename T>
Json ConfigJson(const T& config) {
  return JsonWriteArchive::Write(config);
}
// Parses `text` (named `source` in messages) and reads it over *out (what it leaves out keeps
// *out's values) or over the defaults.
template <typename T>
void PatchConfig(const std::string& text, const std::string& source, T* out) {
  const Json root = ParseJsonStrict(text, source);
  ReadConfig(JsonView(root, source), out);
}
template <typename T>
T ParseConfig(const std::string& text, const std::string& source) {
  T out;
  PatchConfig(text, source, &out);
  return out;
}

}  // namespace coopnav::detail
