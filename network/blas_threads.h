#pragma once
// The system BLAS's threads (no torch: the bundle adjustment's Cholesky
// uses the same BLAS as libtorch's GEMM).
namespace deepaat {

// OpenBLAS (libtorch's GEMM and the bundle adjustment's Cholesky when it is
// the system BLAS) held to one thread, process-wide. Its own workers spin
// (sched_yield) after each call and then compete with torch's pool and
// Ceres' threads for the same cores: on 2 cores a 300k-observation forward
// took 1.42 s with both pools, 1.19-1.24 s with OpenBLAS single-threaded
// (CPU time 2.8 s -> 1.9-2.0 s); the BA's solver crossovers were measured
// this way. A no-op for other BLAS libraries.
void UseSingleThreadedBlas();

}  // namespace deepaat
