// The instruction set the nn kernels run on (every GEMM of the layers, the fused LSTM and its
// gate code). The library holds a portable copy (the build's -march, x86-64-v3 = AVX2 + FMA by
// default) and, on x86-64 builds with dispatch (CMake COOPNAV_DISPATCH, on by default), an
// AVX-512 copy (x86-64-v4); the first nn call picks one for the whole process:
//   COOPNAV_ISA unset or "auto"  the AVX-512 kernels when the CPU (and the OS) support AVX-512
//   COOPNAV_ISA=x86-64-v3        the portable kernels, on any CPU: the numbers of portable
//                                builds, bit for bit, so a run can be repeated on another machine
//   COOPNAV_ISA=x86-64-v4        the AVX-512 kernels; an error if they cannot run here
// Any other value is an error naming the variable and the value (thrown by the first nn call,
// or by KernelIsa()). The two copies agree up to float rounding (other vector widths and
// summation orders), so a run is reproducible bit for bit on the same kernels only.
#pragma once

#include <string>

namespace coopnav::nn {

// "x86-64-v3" or "x86-64-v4" ("native" for the portable copy of a COOPNAV_NATIVE build). Throws
// coopnav::Error on a bad COOPNAV_ISA.
std::string KernelIsa();

}  // namespace coopnav::nn
