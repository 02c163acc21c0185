#pragma once
// A property check for fuzz targets: aborts, so both libFuzzer and the replay driver
// stop on the input that broke it.
#include <cstdio>
#include <cstdlib>

inline void fuzz_require(bool ok, const char* property) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: property violated: %s\n", property);
    std::abort();
  }
}
