#include "eigenquad/platform.hpp"

#include <cerrno>
#include <cstring>
#include <string>

#include <cstdlib>
#include <fstream>
#include <sstream>

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__) && defined(__GLIBC__)
#include <unistd.h>
#endif
#if defined(__unix__) || defined(__APPLE__)
#include <sys/resource.h>
#define EIGENQUAD_HAVE_RLIMIT 1
#endif

namespace eigenquad {

void configureAllocator() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);  // glibc's maximum on 64-bit
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TOP_PAD, 64 * 1024 * 1024);
#endif
}

namespace {
constexpr const char* kHugeTunable = "glibc.malloc.hugetlb=1";

bool tunableSet() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  return t && std::string(t).find("glibc.malloc.hugetlb") != std::string::npos;
}
}  // namespace

void preferHugePages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
  const char* off = std::getenv("EIGENQUAD_HUGE_PAGES");
  if ((off && std::string(off) == "0") || std::getenv("EIGENQUAD_RERUN") || tunableSet() || !argv || !argv[0]) return;
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::stringstream text;
  text << mode.rdbuf();
  if (text.str().find("[madvise]") == std::string::npos) return;
  const char* before = std::getenv("GLIBC_TUNABLES");
  const std::string kept = before ? before : "";
  const std::string tunables = kept.empty() ? kHugeTunable : kept + ":" + kHugeTunable;
  if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  setenv("EIGENQUAD_RERUN", "1", 1);  // not twice, whatever the new process's glibc makes of it
  execv("/proc/self/exe", argv);
  // Still here: no /proc, or not allowed. Carry on as started.
  if (before) setenv("GLIBC_TUNABLES", kept.c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
  unsetenv("EIGENQUAD_RERUN");
#else
  (void)argv;
#endif
}

bool hugePagesRequested() {
#if defined(__linux__) && defined(__GLIBC__)
  return tunableSet();
#else
  return false;
#endif
}

#if defined(EIGENQUAD_HAVE_RLIMIT)
namespace {
bool gSaved = false;
struct rlimit gBefore;
}  // namespace

Status limitAddressSpace(std::size_t bytes) {
  struct rlimit now;
  if (getrlimit(RLIMIT_AS, &now) != 0)
    return Status(ErrorCode::Unsupported, std::string("cannot read the address-space limit: ") + std::strerror(errno));
  if (now.rlim_max != RLIM_INFINITY && bytes > now.rlim_max)
    return Status(ErrorCode::InvalidArgument, "the memory limit of " + std::to_string(bytes >> 20) + " MB is above the hard limit of " +
                                                  std::to_string(now.rlim_max >> 20) + " MB this process may use");
  if (!gSaved) {
    gBefore = now;
    gSaved = true;
  }
  // The heap's free top (M_TOP_PAD keeps up to 64 MB there) would serve allocations past the
  // cap for a while, by how much depending on what ran before: returned to the system first,
  // so the cap holds from here on.
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
  struct rlimit capped = now;
  capped.rlim_cur = static_cast<rlim_t>(bytes);
  if (setrlimit(RLIMIT_AS, &capped) != 0)
    return Status(ErrorCode::Unsupported, std::string("cannot set the address-space limit: ") + std::strerror(errno));
  return Status::success();
}

void restoreAddressSpace() {
  if (gSaved) (void)setrlimit(RLIMIT_AS, &gBefore);
}
#else
Status limitAddressSpace(std::size_t) {
  return Status(ErrorCode::Unsupported, "a memory limit needs setrlimit (Linux, macOS), which this system does not have");
}
void restoreAddressSpace() {}
#endif

}  // namespace eigenquad
