#pragma once
// Every CUDA call goes through COLLIDE_CUDA_CHECK: a failure throws with the call, the place and
// CUDA's own message, and the program reports it on one line with a non-zero exit.
#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace collide {

struct CudaError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline void cuda_check(cudaError_t status, const char* call, const char* file, int line) {
  if (status == cudaSuccess) return;
  std::string what = std::string(file) + ":" + std::to_string(line) + ": " + call + ": " + cudaGetErrorName(status) +
                     ": " + cudaGetErrorString(status);
  // What the user can change: the heaviest kernels (the narrow phases' in double) use ~200
  // registers a thread, which 1024 threads a block exceed.
  if (status == cudaErrorLaunchOutOfResources)
    what += " (a kernel's registers times the threads of a block exceed an SM's: use a smaller --block-size)";
  throw CudaError(what);
}

/// Whether a usable device is present; tests skip (never pass) without one.
inline bool cuda_device_available(std::string& why) {
  int count = 0;
  const cudaError_t status = cudaGetDeviceCount(&count);
  if (status != cudaSuccess) {
    why = std::string("no CUDA device: ") + cudaGetErrorString(status);
    cudaGetLastError();  // clear the sticky error of a failed query
    return false;
  }
  if (count == 0) {
    why = "no CUDA device";
    return false;
  }
  return true;
}

}  // namespace collide

#define COLLIDE_CUDA_CHECK(call) ::collide::cuda_check((call), #call, __FILE__, __LINE__)
