#include "tests/process_memory_view.h"

#include <sys/mman.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

namespace placerec::testing {
namespace {

std::uintptr_t PageBytes() { return static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE)); }

// A mapping's header line: "start-end perms offset dev inode [path]".
bool ParseHeader(const std::string& line, ProcessMapping& mapping) {
  std::istringstream in(line);
  char dash = 0;
  std::string perms, offset, dev, inode;
  in >> std::hex >> mapping.start >> dash >> mapping.end >> perms >> offset >> dev >> inode;
  if (in.fail() || dash != '-') return false;
  std::getline(in >> std::ws, mapping.path);
  return true;
}

}  // namespace

std::vector<ProcessMapping> ProcessMappings() {
  std::vector<ProcessMapping> mappings;
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  while (std::getline(smaps, line)) {
    ProcessMapping header;
    if (ParseHeader(line, header)) {
      mappings.push_back(std::move(header));
    } else if (line.rfind("VmFlags:", 0) == 0 && !mappings.empty()) {
      std::istringstream in(line.substr(8));
      for (std::string flag; in >> flag;) mappings.back().flags.push_back(flag);
    }
  }
  return mappings;
}

std::vector<std::string> MappingFlags(const void* address) {
  const auto at = reinterpret_cast<std::uintptr_t>(address);
  for (ProcessMapping& m : ProcessMappings()) {
    if (m.start <= at && at < m.end) return std::move(m.flags);
  }
  return {};
}

std::size_t ResidentPages(const void* data, std::size_t bytes) {
  const auto start = reinterpret_cast<std::uintptr_t>(data) / PageBytes() * PageBytes();
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes + PageBytes() - 1) / PageBytes() * PageBytes();
  std::vector<unsigned char> resident((end - start) / PageBytes());
  if (resident.empty() || mincore(reinterpret_cast<void*>(start), end - start, resident.data()) != 0) return 0;
  std::size_t n = 0;
  for (const unsigned char r : resident) n += r & 1;
  return n;
}

}  // namespace placerec::testing
