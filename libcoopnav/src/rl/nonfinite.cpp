#include "rl/nonfinite.hpp"

#include <cmath>
#include <sstream>

#include "coopnav/obs/layout.hpp"

namespace coopnav::detail {

std::string DescribeNonFinite(const nn::Matrix& m, const std::string& name, Layout layout, int window,
                              const ObsLayout& obs) {
  const int d = obs.dim();
  if (AllFinite(m)) return "";
  for (nn::Index r = 0; r < m.rows(); ++r) {
    for (nn::Index c = 0; c < m.cols(); ++c) {
      const float v = m(r, c);
      if (std::isfinite(v)) continue;
      const int ci = static_cast<int>(c), ri = static_cast<int>(r);
      std::ostringstream s;
      s << name << ": ";
      switch (layout) {
        case Layout::kPlain:
          s << "row " << r << ", column " << c;
          break;
        case Layout::kWindows:
          s << "sample " << ri / window << ", window step " << ri % window << ", observation index " << c << " ("
            << obs.FieldName(ci) << ")";
          break;
        case Layout::kJointObs:
          s << "sample " << r << ", agent " << ci / d << " observation index " << ci % d << " ("
            << obs.FieldName(ci % d) << ")";
          break;
        case Layout::kJointActions:
          s << "sample " << r << ", agent " << ci / kActionDim << " action component " << ci % kActionDim;
          break;
        case Layout::kObs:
          s << "agent " << r << " observation index " << c << " (" << obs.FieldName(ci) << ")";
          break;
      }
      s << " = " << v;
      return s.str();
    }
  }
  return "";
}

std::string GuardedStep(nn::Adam* adam, float loss, const std::string& name, const nn::GradientHook& hook) {
  if (hook) hook(name, adam->parameters());
  if (!std::isfinite(loss)) {
    std::ostringstream s;
    s << name << " loss = " << loss;
    return s.str();
  }
  // Adam refuses a non-finite gradient itself (parameters and moments untouched).
  if (std::isfinite(adam->Step())) return "";
  return name + " gradient of " + adam->FirstNonFiniteGradient();
}

}  // namespace coopnav::detail
