#include "tests/bench/scale/process_memory.h"

#include <sys/resource.h>

#include <algorithm>
#include <fstream>
#include <string>

namespace placerec::bench::scale {
namespace {

// kB fields of /proc/self/status ("VmRSS", "VmHWM"), in bytes.
std::size_t ProcStatusBytes(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(field) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) return static_cast<std::size_t>(std::stoull(line.substr(prefix.size()))) * 1024;
  }
  return 0;
}

// The peak before the last reset (the process is single-threaded here).
std::size_t peak_before_reset = 0;

}  // namespace

std::size_t RssBytes() { return ProcStatusBytes("VmRSS"); }
std::size_t RssAnonBytes() { return ProcStatusBytes("RssAnon"); }
std::size_t RssFileBytes() { return ProcStatusBytes("RssFile"); }
long MajorFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_majflt;
}
std::size_t PeakRssBytes() { return ProcStatusBytes("VmHWM"); }
std::size_t OverallPeakRssBytes() { return std::max(peak_before_reset, PeakRssBytes()); }

bool ResetPeakRss() {
  peak_before_reset = std::max(peak_before_reset, PeakRssBytes());
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

}  // namespace placerec::bench::scale
