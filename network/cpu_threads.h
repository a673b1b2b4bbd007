#pragma once
// Threads of the network's CPU kernels.
namespace deepaat {

// torch's intra-op pool gets num_threads; OpenBLAS (libtorch's GEMM when it
// is the system BLAS) one. OpenBLAS's own workers spin (sched_yield) after
// each call and then compete with torch's pool for the same cores: on 2
// cores a 300k-observation forward took 1.42 s with both pools, 1.24 s with
// OpenBLAS single-threaded (CPU time 2.8 s -> 2.0 s). Process-wide: the
// sparse Cholesky of the bundle adjustment then runs single-threaded BLAS
// too, which measured no slower. A no-op for other BLAS libraries.
void SetCpuThreads(int num_threads);

}  // namespace deepaat
