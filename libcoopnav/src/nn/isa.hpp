// The nn kernels of this process (nn/isa_kernels.hpp).
#pragma once

#include "nn/isa_kernels.hpp"

namespace coopnav::nn::detail {

inline const KernelTable& Kernels() { return PortableKernels(); }

}  // namespace coopnav::nn::detail
