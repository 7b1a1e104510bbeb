// libFuzzer target: the (E)WKB reader (src/core/wkb.cpp) on arbitrary bytes,
// directly and through ppc_add_edge / ppc_add_parcel; whatever parses must
// write back and re-parse to the same geometry. See fuzz_inputs.h.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string v = ppc_fuzz::check_wkb(data, size);
  if (!v.empty()) {
    std::fprintf(stderr, "fuzz_wkb: property violated: %s\n", v.c_str());
    std::abort();
  }
  return 0;
}
