// The portable copy of the dispatched kernels (nn/isa_kernels.hpp), compiled with the library's
// own flags: the ordinary Eigen, and the expressions of the code before dispatch, so a run on
// these kernels (COOPNAV_ISA=x86-64-v3) gives the numbers of earlier portable builds bit for bit.
#include "nn/eigen_config.hpp"  // first: configures Eigen

#include <Eigen/Core>

#ifndef COOPNAV_PORTABLE_ISA_NAME
#define COOPNAV_PORTABLE_ISA_NAME "x86-64-v3"
#endif
#define COOPNAV_KERNEL_NS isa_v3
#define COOPNAV_KERNEL_CHUNK 0
#define COOPNAV_KERNEL_ISA_NAME COOPNAV_PORTABLE_ISA_NAME
#include "nn/isa_kernels_impl.hpp"

namespace coopnav::nn::detail {

const KernelTable& PortableKernels() { return isa_v3::kTable; }

}  // namespace coopnav::nn::detail
