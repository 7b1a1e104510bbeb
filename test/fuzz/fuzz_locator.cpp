// libFuzzer target: the stored-map reader, i.e. the batch region locator
// (src/core/locate.cpp) on hand-written region rows through the C API, its
// answers checked against brute force. See locator_inputs.h.
#include <cstdio>
#include <cstdlib>

#include "locator_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string v = ppc_fuzz::check_locator(data, size);
  if (!v.empty()) {
    std::fprintf(stderr, "fuzz_locator: property violated: %s\n", v.c_str());
    std::abort();
  }
  return 0;
}
