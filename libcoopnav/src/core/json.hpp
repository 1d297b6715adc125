// Internal JSON helpers (nlohmann::json stays inside src/). Strict parsing for every file the
// library reads: duplicate keys, excessive nesting, non-finite numbers and unknown keys are
// errors, and every message names the file and the JSON pointer of the offending value:
//   maze_x.json: /obstacles/3/box/size: expected 3 positive numbers
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace coopnav::detail {

using Json = nlohmann::json;

inline constexpr int kMaxJsonDepth = 64;

// Parses `text` (the contents of `source`, used in messages); rejects duplicate keys and
// nesting deeper than kMaxJsonDepth.
Json ParseJsonStrict(const std::string& text, const std::string& source);

// A view of one JSON value with its location, for reading config structs field by field.
class JsonView {
 public:
  JsonView(const Json& value, std::string source, std::string pointer = "");

  const Json& json() const { return *value_; }
  const std::string& source() const { return source_; }
  const std::string& pointer() const { return pointer_; }
  // "file: /pointer" (or "file: /" for the root).
  std::string Where() const;
  [[noreturn]] void Fail(const std::string& what) const;

  bool IsObject() const { return value_->is_object(); }
  bool IsArray() const { return value_->is_array(); }
  bool Has(const std::string& key) const;
  JsonView operator[](const std::string& key) const;  // required key of an object
  JsonView operator[](std::size_t index) const;       // element of an array
  std::size_t Size() const;                           // array length (throws if not an array)

  void ExpectObject() const;
  void ExpectArray() const;
  // Throws if the object holds a key not in `allowed`.
  void ExpectOnlyKeys(const std::vector<std::string>& allowed) const;

  double Number() const;  // finite number
  double NumberIn(double lo, double hi) const;
  double PositiveNumber() const;
  std::int64_t Integer() const;
  std::int64_t IntegerIn(std::int64_t lo, std::int64_t hi) const;
  bool Bool() const;
  std::string String() const;
  std::string StringOneOf(const std::vector<std::string>& options) const;
  Eigen::Vector3d Vector3() const;
  Eigen::Vector2d Vector2() const;

 private:
  const Json* value_;
  std::string source_;
  std::string pointer_;
};

// Reads the fields of one JSON object into a config struct. Every field is optional (the struct
// holds the defaults) unless fetched with Required(); Finish() rejects keys nobody asked for.
//   FieldReader r(view);
//   r.Number("dt", &config.dt, 1e-4, 1.0);
//   r.Finish();
class FieldReader {
 public:
  explicit FieldReader(const JsonView& object);

  void Number(const std::string& key, double* out, double lo = -1e300, double hi = 1e300);
  void Number(const std::string& key, float* out, double lo = -1e300, double hi = 1e300);
  void Integer(const std::string& key, int* out, std::int64_t lo, std::int64_t hi);
  void Integer(const std::string& key, std::int64_t* out, std::int64_t lo, std::int64_t hi);
  void Bool(const std::string& key, bool* out);
  void String(const std::string& key, std::string* out);
  // Marks `key` as known; true if present.
  bool Has(const std::string& key);
  // The value of a present key (marks it as known); throws naming the key if it is missing.
  JsonView Required(const std::string& key);
  const JsonView& view() const { return view_; }
  void Finish() const;

 private:
  JsonView view_;
  std::set<std::string> known_;
};

}  // namespace coopnav::detail
