// Tests generated from the config field lists (src/*/config_json.hpp): every field a struct's
// Serialize declares is walked, so a new field is covered without a new test.
#include "train/config_json.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>

#include "coopnav/core/error.hpp"

namespace {

using coopnav::detail::EnumNames;
using coopnav::detail::StringCheck;

// One declared field of a walked struct: its JSON pointer, its bounds (numbers) and a change of
// its value in the walked struct to another one inside the bounds.
struct Field {
  std::string pointer;
  enum class Kind { kNumber, kInteger, kOther } kind = Kind::kOther;
  double lo = 0, hi = 0;              // kNumber
  std::int64_t int_lo = 0, int_hi = 0;  // kInteger
  std::string doc;
  std::function<void()> change;
};

// The third archive: lists the fields of a struct instance (the test's "documenting" archive).
class FieldListArchive {
 public:
  FieldListArchive(std::string prefix, std::vector<Field>* out) : prefix_(std::move(prefix)), out_(out) {}

  template <typename T>
  void Visit(const char* name, T* v, double lo, double hi, const char* doc) {
    Field f = Make(name, doc);
    if constexpr (std::is_floating_point_v<T>) {
      f.kind = Field::Kind::kNumber;
      f.lo = lo;
      f.hi = hi;
      f.change = [v, lo, hi] {
        const double d = *v;
        *v = static_cast<T>(d < hi ? d + std::min(0.01, (hi - d) / 2) : d - std::min(0.01, (d - lo) / 2));
      };
    } else {
      f.kind = Field::Kind::kInteger;
      f.int_lo = static_cast<std::int64_t>(lo);
      f.int_hi = hi >= 9.2e18 ? INT64_MAX : static_cast<std::int64_t>(hi);
      const std::int64_t int_hi = f.int_hi;
      f.change = [v, int_hi] { *v = static_cast<std::int64_t>(*v) < int_hi ? *v + 1 : *v - 1; };
    }
    out_->push_back(std::move(f));
  }
  void Visit(const char* name, bool* v, const char* doc) {
    Field f = Make(name, doc);
    f.change = [v] { *v = !*v; };
    out_->push_back(std::move(f));
  }
  template <typename E>
  void VisitEnum(const char* name, E* v, const EnumNames<E>& names, const char* doc) {
    Field f = Make(name, doc);
    f.change = [v, names] { *v = *v == names.front().second ? names.back().second : names.front().second; };
    out_->push_back(std::move(f));
  }
  void VisitList(const char* name, std::vector<std::string>* v, const char* doc, const char* = nullptr,
                 StringCheck = nullptr) {
    Field f = Make(name, doc);
    f.change = [v] { v->push_back("maze_02"); };
    out_->push_back(std::move(f));
  }
  template <typename T>
  void VisitSection(const char* name, T* section, const char* /*doc*/) {
    FieldListArchive sub(prefix_ + "/" + name, out_);
    coopnav::detail::Serialize(&sub, section);
  }
  // An optional section is walked switched on (the walked struct gets it), so its fields are covered.
  template <typename T>
  void VisitOptional(const char* name, std::optional<T>* section, const char* /*doc*/) {
    if (!section->has_value()) section->emplace();
    FieldListArchive sub(prefix_ + "/" + name, out_);
    coopnav::detail::Serialize(&sub, &**section);
  }
  template <typename T>
  void VisitPreset(const char*, T*, const std::vector<std::pair<std::string, T>>&, const char*) {}
  void Ignore(const char*, const char*) {}
  template <typename F>
  void Rule(F&&) {}

 private:
  Field Make(const char* name, const char* doc) const {
    Field f;
    f.pointer = prefix_ + "/" + name;
    f.doc = doc;
    return f;
  }
  std::string prefix_;
  std::vector<Field>* out_;
};

// {"a": {"b": value}} for the pointer /a/b.
nlohmann::json AtPointer(const std::string& pointer, nlohmann::json value) {
  nlohmann::json root = nlohmann::json::object();
  root[nlohmann::json::json_pointer(pointer)] = std::move(value);
  return root;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const coopnav::Error& e) {
    return e.what();
  }
  return "no error";
}

// Walks every field of Config (read with `parse`, written with `write`).
template <typename Config>
void CheckEveryField(const std::function<Config(const std::string&, const std::string&)>& parse,
                     const std::function<std::string(const Config&)>& write) {
  Config walked;
  std::vector<Field> fields;
  FieldListArchive lister("", &fields);
  coopnav::detail::Serialize(&lister, &walked);
  REQUIRE(fields.size() > 10);
  std::set<std::string> pointers;
  for (const Field& f : fields) {
    INFO(f.pointer);
    CHECK(pointers.insert(f.pointer).second);
    CHECK_FALSE(f.doc.empty());
  }

  // Writing then reading gives back the struct: the defaults, and each field changed alone.
  const Config defaults = walked;
  CHECK(write(parse(write(defaults), "defaults.json")) == write(defaults));
  for (const Field& f : fields) {
    INFO(f.pointer);
    walked = defaults;
    f.change();
    const std::string text = write(walked);
    REQUIRE(text != write(defaults));
    std::string back;
    const std::string error = ErrorOf([&] { back = write(parse(text, "changed.json")); });
    if (error == "no error") {
      CHECK(back == text);
    } else {
      // Only a rule between fields may refuse the changed value, and it names the field.
      const std::string key = f.pointer.substr(f.pointer.rfind('/') + 1);
      CHECK_THAT(error, Catch::Contains(key) && !Catch::Contains("expected a number in") &&
                            !Catch::Contains("expected an integer in"));
    }
  }

  // Each numeric field's bounds are enforced, with the file and the JSON pointer in the message.
  for (const Field& f : fields) {
    INFO(f.pointer);
    if (f.kind == Field::Kind::kNumber) {
      const double bad = f.hi + std::max(1.0, std::fabs(f.hi));
      std::ostringstream expected;
      expected << "b.json: " << f.pointer << ": expected a number in [" << f.lo << ", " << f.hi << "], got " << bad;
      CHECK(ErrorOf([&] { parse(AtPointer(f.pointer, bad).dump(), "b.json"); }) == expected.str());
    } else if (f.kind == Field::Kind::kInteger) {
      const std::int64_t bad = f.int_hi < INT64_MAX ? f.int_hi + 1 : f.int_lo - 1;
      const std::string expected = "b.json: " + f.pointer + ": expected an integer in [" + std::to_string(f.int_lo) +
                                   ", " + std::to_string(f.int_hi) + "], got " + std::to_string(bad);
      CHECK(ErrorOf([&] { parse(AtPointer(f.pointer, bad).dump(), "b.json"); }) == expected);
    }
  }
}

}  // namespace

TEST_CASE("Every field of the MASAC training config round-trips and has its bounds enforced", "[train][config]") {
  CheckEveryField<coopnav::TrainConfig>(coopnav::ParseTrainConfig, coopnav::TrainConfigToJson);
}

TEST_CASE("Every field of the MAPPO training config round-trips and has its bounds enforced", "[train][config]") {
  CheckEveryField<coopnav::MappoTrainConfig>(coopnav::ParseMappoTrainConfig, coopnav::MappoTrainConfigToJson);
}
