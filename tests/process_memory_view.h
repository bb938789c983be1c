// What the kernel says of this process's memory, for tests of the advice
// the code gives on mapped descriptor files (Linux: /proc/self/smaps and
// mincore(2)).
//
//   EXPECT_THAT(MappingFlags(mapped.data), Contains("rr"));  // MADV_RANDOM given
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace placerec::testing {

// One mapping of /proc/self/smaps.
struct ProcessMapping {
  std::uintptr_t start = 0;
  std::uintptr_t end = 0;
  std::string path;                // the file mapped; empty for anonymous memory
  std::vector<std::string> flags;  // VmFlags ("rr": random reads advised)
};

// Every mapping of this process; empty when smaps cannot be read.
std::vector<ProcessMapping> ProcessMappings();

// The VmFlags of the mapping that holds `address`; empty when none does.
std::vector<std::string> MappingFlags(const void* address);

// How many of the pages [data, data + bytes) lies on are resident: in the
// page cache for a file mapping (mincore).
std::size_t ResidentPages(const void* data, std::size_t bytes);

}  // namespace placerec::testing
