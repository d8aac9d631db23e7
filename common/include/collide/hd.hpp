#pragma once
// One marker for code compiled on both sides: under nvcc it becomes __host__ __device__,
// elsewhere nothing, so a build without CUDA still compiles and tests the same geometry.
#if defined(__CUDACC__)
#define COLLIDE_HD __host__ __device__
#define COLLIDE_HD_INLINE __host__ __device__ __forceinline__
#else
#define COLLIDE_HD
#define COLLIDE_HD_INLINE inline
#endif

// Loops over a triangle's three vertices or edges that index arrays by the loop's counter: on the
// device an index the compiler cannot resolve puts the array in local memory (a stack frame each
// thread reads at every full triangle test), so those loops are unrolled there.
#if defined(__CUDA_ARCH__)
#define COLLIDE_UNROLL _Pragma("unroll")
#else
#define COLLIDE_UNROLL
#endif
