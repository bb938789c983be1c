// What a fuzz target does when a property of the code under test is broken:
// say which, then abort, so libFuzzer (or the corpus replay) records the
// input as a crash.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace placerec::fuzz {

inline void Check(bool holds, const char* property) {
  if (holds) return;
  std::fprintf(stderr, "fuzz property broken: %s\n", property);
  std::abort();
}

}  // namespace placerec::fuzz
