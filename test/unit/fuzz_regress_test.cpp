// Replays the fuzz inputs: every crash libFuzzer found (test/fuzz/regress/
// <target>/) and the seed corpora (test/fuzz/corpus/<target>/), through the
// same decoding, pipeline and checks as the fuzz targets (fuzz_inputs.h).
// A stored input must now run to a normal return with every property held.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../fuzz/fuzz_inputs.h"
#include "../fuzz/locator_inputs.h"

namespace fs = std::filesystem;

namespace {

// test/fuzz, found from this file's path (the build defines no source dir).
fs::path fuzz_dir() { return fs::path(__FILE__).parent_path().parent_path() / "fuzz"; }

std::vector<fs::path> inputs(const std::string& kind, const std::string& target) {
  std::vector<fs::path> out;
  fs::path d = fuzz_dir() / kind / target;
  if (!fs::is_directory(d)) return out;
  for (const auto& e : fs::directory_iterator(d))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint8_t> read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

template <class Check>
void replay(const std::string& target, Check check) {
  ASSERT_TRUE(fs::is_directory(fuzz_dir() / "corpus" / target)) << fuzz_dir();
  size_t n = 0;
  for (const char* kind : {"regress", "corpus"})
    for (const fs::path& p : inputs(kind, target)) {
      std::vector<uint8_t> b = read(p);
      // an empty file is a valid input; hand the checks a non-null pointer
      static const uint8_t none = 0;
      EXPECT_EQ(check(b.empty() ? &none : b.data(), b.size()), "") << p;
      ++n;
    }
  EXPECT_GT(n, 0u);
}

}  // namespace

TEST(FuzzRegress, WkbInputs) { replay("fuzz_wkb", ppc_fuzz::check_wkb); }

TEST(FuzzRegress, PipelineInputs) { replay("fuzz_pipeline", ppc_fuzz::check_pipeline); }

TEST(FuzzRegress, LocatorInputs) { replay("fuzz_locator", ppc_fuzz::check_locator); }
