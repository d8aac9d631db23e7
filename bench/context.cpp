// Machine and build facts for every result file: GPU, driver, CUDA runtime, CPU, build, commit.
#include <cctype>
#include <cstdio>
#include <fstream>

#include "bench.hpp"
#include "collide_commit.hpp"

#if COLLIDE_HAVE_CUDA
#include <cuda_runtime.h>
#endif

namespace collide::bench {
namespace {

[[maybe_unused]] std::string command_output(const std::string& command) {  // CUDA builds only
  std::string out;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[256];
    while (fgets(buffer, sizeof buffer, pipe)) out += buffer;
    pclose(pipe);
  }
  while (!out.empty() && std::isspace(static_cast<unsigned char>(out.back()))) out.pop_back();
  return out;
}

[[maybe_unused]] std::string version_string(int v) {
  return std::to_string(v / 1000) + "." + std::to_string(v % 1000 / 10);
}

}  // namespace

std::string Context::device_slug() const {
  if (gpu_name == "none") return "cpu";
  std::string slug;
  for (char c : gpu_name) {
    if (std::isalnum(static_cast<unsigned char>(c))) slug += char(std::tolower(static_cast<unsigned char>(c)));
    else if (!slug.empty() && slug.back() != '-') slug += '-';
  }
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  return slug;
}

Context machine_context() {
  Context c;
#if COLLIDE_HAVE_CUDA
  int count = 0;
  if (cudaGetDeviceCount(&count) == cudaSuccess && count > 0) {
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess) {
      c.gpu_name = prop.name;
      c.gpu_sms = std::to_string(prop.multiProcessorCount);
    }
    int driver = 0, runtime = 0;
    if (cudaDriverGetVersion(&driver) == cudaSuccess) c.driver = version_string(driver);
    if (cudaRuntimeGetVersion(&runtime) == cudaSuccess) c.cuda_runtime = version_string(runtime);
    const std::string smi = command_output("nvidia-smi --query-gpu=driver_version --format=csv,noheader 2>/dev/null");
    if (!smi.empty()) c.driver = smi;
  } else {
    cudaGetLastError();
  }
#endif
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0) {
      c.cpu_model = line.substr(line.find(':') + 2);
      break;
    }
  c.build_type = COLLIDE_BUILD_TYPE;
  c.commit = COLLIDE_COMMIT;  // the commit the binary was built from, recorded at build time
  return c;
}

}  // namespace collide::bench
