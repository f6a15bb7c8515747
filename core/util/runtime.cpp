#include "core/util/runtime.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace pd {

int runtime_threads() {
  if (const char* t = std::getenv("POINTDRAPE_THREADS"); t && std::atoi(t) > 0) return std::atoi(t);
  unsigned n = std::thread::hardware_concurrency();
  return n ? static_cast<int>(n) : 1;
}

void configure_runtime(int argc, char** argv) {
  std::string threads = std::to_string(runtime_threads());
  setenv("OMP_NUM_THREADS", threads.c_str(), 0);  // before the re-exec: libgomp reads it at load
  setenv("OPENBLAS_NUM_THREADS", "1", 0);
  // Spinning OpenMP workers stall badly when the cores are shared (measured:
  // a 29 ms forward took 2 s with the default policy under load).
  setenv("OMP_WAIT_POLICY", "passive", 0);
  const char* tun = std::getenv("GLIBC_TUNABLES");
  if ((!tun || !std::strstr(tun, "hugetlb")) && !std::getenv("POINTDRAPE_NO_REEXEC")) {
    std::string v = tun && *tun ? std::string(tun) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
    setenv("GLIBC_TUNABLES", v.c_str(), 1);
    setenv("POINTDRAPE_NO_REEXEC", "1", 1);  // never loop
    execv("/proc/self/exe", argv);
    // exec failed: carry on without hugetlb.
  }
  (void)argc;
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
}

}  // namespace pd
