#include "core/json.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "coopnav/core/error.hpp"

namespace coopnav::detail {
namespace {

// Escapes a key for a JSON pointer (RFC 6901).
std::string EscapePointerToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string Describe(const Json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

}  // namespace

Json ParseJsonStrict(const std::string& text, const std::string& source) {
  // Where the parser is, one frame per open object or array, so that a duplicate key deep in a
  // file is reported with its JSON pointer; each object's keys so far, to detect the duplicate.
  struct Frame {
    bool array = false;
    long index = -1;       // arrays: the element being read
    std::string key;       // objects: the member being read
    std::set<std::string> keys;
  };
  std::vector<Frame> frames;
  auto pointer = [&] {
    std::string p;
    for (const Frame& f : frames) p += "/" + (f.array ? std::to_string(f.index) : EscapePointerToken(f.key));
    return p;
  };
  auto callback = [&](int depth, Json::parse_event_t event, Json& parsed) -> bool {
    if (depth > kMaxJsonDepth) {
      throw Error(source + ": nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    }
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        frames.emplace_back();
        frames.back().array = event == Json::parse_event_t::array_start;
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        if (!frames.empty()) frames.pop_back();
        break;
      case Json::parse_event_t::key: {
        const std::string key = parsed.get<std::string>();
        if (!frames.empty()) {
          frames.back().key = key;
          if (!frames.back().keys.insert(key).second) throw Error(source + ": " + pointer() + ": duplicate key \"" + key + "\"");
        }
        break;
      }
      case Json::parse_event_t::value:
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        break;
    }
    return true;
  };
  try {
    return Json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const Error&) {
    throw;
  } catch (const Json::exception& e) {
    std::string what = e.what();
    // nlohmann's messages start with "[json.exception.parse_error.101] "; keep the rest.
    const auto close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
    throw Error(source + ": invalid JSON: " + what);
  }
}

JsonView::JsonView(const Json& value, std::string source, std::string pointer)
    : value_(&value), source_(std::move(source)), pointer_(std::move(pointer)) {}

std::string JsonView::Where() const { return source_ + ": " + (pointer_.empty() ? "/" : pointer_); }

void JsonView::Fail(const std::string& what) const { throw Error(Where() + ": " + what); }

bool JsonView::Has(const std::string& key) const {
  return value_->is_object() && value_->find(key) != value_->end();
}

JsonView JsonView::operator[](const std::string& key) const {
  ExpectObject();
  const auto it = value_->find(key);
  if (it == value_->end()) Fail("missing required key \"" + key + "\"");
  return JsonView(*it, source_, pointer_ + "/" + EscapePointerToken(key));
}

JsonView JsonView::operator[](std::size_t index) const {
  ExpectArray();
  if (index >= value_->size()) Fail("index " + std::to_string(index) + " out of range");
  return JsonView((*value_)[index], source_, pointer_ + "/" + std::to_string(index));
}

std::size_t JsonView::Size() const {
  ExpectArray();
  return value_->size();
}

void JsonView::ExpectObject() const {
  if (!value_->is_object()) Fail("expected an object, got " + Describe(*value_));
}

void JsonView::ExpectArray() const {
  if (!value_->is_array()) Fail("expected an array, got " + Describe(*value_));
}

void JsonView::ExpectOnlyKeys(const std::vector<std::string>& allowed) const {
  ExpectObject();
  for (const auto& item : value_->items()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || item.key() == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(Where() + (pointer_.empty() ? "" : "/") + EscapePointerToken(item.key()) +
                  ": unknown key (allowed: " + list + ")");
    }
  }
}

double JsonView::Number() const {
  if (!value_->is_number()) Fail("expected a number, got " + Describe(*value_));
  const double v = value_->get<double>();
  if (!std::isfinite(v)) Fail("expected a finite number, got " + Describe(*value_));
  return v;
}

double JsonView::NumberIn(double lo, double hi) const {
  const double v = Number();
  if (v < lo || v > hi) {
    std::ostringstream s;
    s << "expected a number in [" << lo << ", " << hi << "], got " << v;
    Fail(s.str());
  }
  return v;
}

double JsonView::PositiveNumber() const {
  const double v = Number();
  if (!(v > 0)) Fail("expected a positive number, got " + Describe(*value_));
  return v;
}

std::int64_t JsonView::Integer() const {
  if (!value_->is_number_integer()) Fail("expected an integer, got " + Describe(*value_));
  if (value_->is_number_unsigned() && value_->get<std::uint64_t>() >
                                          static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    Fail("integer out of range: " + Describe(*value_));
  }
  return value_->get<std::int64_t>();
}

std::int64_t JsonView::IntegerIn(std::int64_t lo, std::int64_t hi) const {
  const std::int64_t v = Integer();
  if (v < lo || v > hi) {
    Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
         std::to_string(v));
  }
  return v;
}

bool JsonView::Bool() const {
  if (!value_->is_boolean()) Fail("expected true or false, got " + Describe(*value_));
  return value_->get<bool>();
}

std::string JsonView::String() const {
  if (!value_->is_string()) Fail("expected a string, got " + Describe(*value_));
  return value_->get<std::string>();
}

std::string JsonView::StringOneOf(const std::vector<std::string>& options) const {
  const std::string v = String();
  for (const auto& o : options)
    if (v == o) return v;
  std::string list;
  for (const auto& o : options) list += (list.empty() ? "" : ", ") + o;
  Fail("expected one of " + list + ", got \"" + v + "\"");
}

Eigen::Vector3d JsonView::Vector3() const {
  if (!value_->is_array() || value_->size() != 3) Fail("expected 3 numbers, got " + Describe(*value_));
  return {(*this)[0].Number(), (*this)[1].Number(), (*this)[2].Number()};
}

Eigen::Vector2d JsonView::Vector2() const {
  if (!value_->is_array() || value_->size() != 2) Fail("expected 2 numbers, got " + Describe(*value_));
  return {(*this)[0].Number(), (*this)[1].Number()};
}

FieldReader::FieldReader(const JsonView& object) : view_(object) { view_.ExpectObject(); }

bool FieldReader::Has(const std::string& key) {
  known_.insert(key);
  return view_.Has(key);
}

JsonView FieldReader::Required(const std::string& key) {
  known_.insert(key);
  return view_[key];
}

void FieldReader::Number(const std::string& key, double* out, double lo, double hi) {
  if (Has(key)) *out = view_[key].NumberIn(lo, hi);
}

void FieldReader::Number(const std::string& key, float* out, double lo, double hi) {
  if (Has(key)) *out = static_cast<float>(view_[key].NumberIn(lo, hi));
}

void FieldReader::Integer(const std::string& key, int* out, std::int64_t lo, std::int64_t hi) {
  if (Has(key)) *out = static_cast<int>(view_[key].IntegerIn(lo, hi));
}

void FieldReader::Integer(const std::string& key, std::int64_t* out, std::int64_t lo, std::int64_t hi) {
  if (Has(key)) *out = view_[key].IntegerIn(lo, hi);
}

void FieldReader::Bool(const std::string& key, bool* out) {
  if (Has(key)) *out = view_[key].Bool();
}

void FieldReader::String(const std::string& key, std::string* out) {
  if (Has(key)) *out = view_[key].String();
}

void FieldReader::Finish() const {
  view_.ExpectOnlyKeys(std::vector<std::string>(known_.begin(), known_.end()));
}

}  // namespace coopnav::detail
