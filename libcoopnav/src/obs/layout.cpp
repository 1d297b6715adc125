#include "coopnav/obs/layout.hpp"

#include "coopnav/core/error.hpp"

namespace coopnav {

ObsLayout::ObsLayout() {
  for (const ObsBlock& b : kObsBlocks) Append(b.name, b.size, b.low, b.high);
}

const ObsLayout& ObsLayout::Paper() {
  static const ObsLayout paper;
  return paper;
}

void ObsLayout::Append(const char* name, int size, float low, float high) {
  COOPNAV_THROW_UNLESS(name != nullptr && *name != '\0', "ObsLayout: a block needs a name");
  COOPNAV_THROW_UNLESS(Find(name) == nullptr, "ObsLayout: block \"" << name << "\" is already in the layout");
  COOPNAV_THROW_UNLESS(size >= 1, "ObsLayout: block \"" << name << "\" needs size >= 1, got " << size);
  COOPNAV_THROW_UNLESS(low < high, "ObsLayout: block \"" << name << "\" needs low < high, got [" << low << ", " << high << "]");
  blocks_.push_back({name, dim_, size, low, high});
  dim_ += size;
}

const ObsBlock* ObsLayout::Find(std::string_view name) const {
  for (const ObsBlock& b : blocks_)
    if (name == b.name) return &b;
  return nullptr;
}

const char* ObsLayout::FieldName(int index) const {
  for (const ObsBlock& b : blocks_)
    if (index >= b.begin && index < b.begin + b.size) return b.name;
  return "?";
}

std::string ObsLayout::Describe() const {
  std::string out;
  for (const ObsBlock& b : blocks_) {
    if (!out.empty()) out += ',';
    out += b.name;
    out += ':';
    out += std::to_string(b.size);
  }
  return out;
}

const char* ObsFieldName(int index) {
  for (const ObsBlock& b : kObsBlocks)
    if (index >= b.begin && index < b.begin + b.size) return b.name;
  return "?";
}

}  // namespace coopnav
