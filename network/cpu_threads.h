#pragma once
// Threads of the CPU kernels: torch's pool, and the system BLAS.

namespace deepaat {

// torch's intra-op pool gets num_threads for the calling thread (OpenMP
// keeps the count per thread, so concurrent callers each get theirs), BLAS
// one (blas_threads.h).
void SetCpuThreads(int num_threads);

}  // namespace deepaat
