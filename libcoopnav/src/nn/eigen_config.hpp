// Included first by every nn source file, before any Eigen header.
//
// Eigen's GEMM packs its operands into blocks that it puts on the stack only up to
// EIGEN_STACK_ALLOCATION_LIMIT (128 KiB by default) and mallocs otherwise, on every call. The
// actor's GEMMs (e.g. 2048 x 128 x 512) need a few hundred KiB, so with the default every
// training step would hit the heap. 2 MiB keeps them on the stack (well inside the 8 MiB default
// thread stack); larger products still fall back to the heap. The value is set for every target
// that links coopnav (libcoopnav/CMakeLists.txt); this fallback only serves builds without it.
#pragma once

#ifndef EIGEN_STACK_ALLOCATION_LIMIT
#define EIGEN_STACK_ALLOCATION_LIMIT 2097152
#endif
