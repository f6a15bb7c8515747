// Process set-up that changes libtorch speed 2-4x on this class of machine
// (docs/ARCHITECTURE.md, "Runtime"): malloc tuning so big tensors are not
// mmap'd/unmapped on every allocation, hugetlb via GLIBC_TUNABLES, and a fixed
// thread count for OpenMP/BLAS so they do not oversubscribe.
#pragma once

namespace pd {

// Call first thing in main(). May re-exec the process once to put
// GLIBC_TUNABLES=glibc.malloc.hugetlb=1 into effect (argv is passed through).
void configure_runtime(int argc, char** argv);

// Threads for torch intra-op / OpenMP ($POINTDRAPE_THREADS or the core count).
int runtime_threads();

}  // namespace pd
