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
