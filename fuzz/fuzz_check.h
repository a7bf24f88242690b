// Shared by the fuzz targets: a failed property is a crash libFuzzer reports.
#pragma once

#include <cstdio>
#include <cstdlib>

#define KINEFIT_FUZZ_CHECK(condition)                                              \
  do {                                                                             \
    if (!(condition)) {                                                            \
      std::fprintf(stderr, "fuzz property failed: %s (%s:%d)\n", #condition, __FILE__, __LINE__); \
      std::abort();                                                                \
    }                                                                              \
  } while (0)
