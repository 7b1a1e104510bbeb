// libFuzzer target: M1 load, M2 skeletonize, M3 assign and M4 merge through
// the C API (ppc_core.h) on small random cadastral inputs decoded from the
// bytes, with invariant checks on every result row. See fuzz_inputs.h for
// the input format and the properties.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string v = ppc_fuzz::check_pipeline(data, size);
  if (!v.empty()) {
    std::fprintf(stderr, "fuzz_pipeline: property violated: %s\n", v.c_str());
    std::abort();
  }
  return 0;
}
