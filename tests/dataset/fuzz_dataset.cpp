// libFuzzer entry for the dataset reader: the input is an HDF5 file image, opened in memory with
// HDF5's core driver, validated, and read completely. Any seegrasp::Error (or ConfigError) is the
// expected outcome for a malformed input; a crash, a sanitizer report or another exception is a
// finding.
//
// Two modes, chosen by the environment:
//   (default)                   in this process only (ReaderOptions::isolate = false): hundreds
//                               of inputs a second, so the fuzzer explores. A crash inside
//                               libhdf5 1.10.8 shows here as a crash.
//   SEEGRASP_FUZZ_CONTAINED=1   the way the library opens any file: first in its checker
//                               process, then in this one. tools/fuzz.sh replays every crash of
//                               the first mode this way: one that happened inside libhdf5 and
//                               that the checker contains (an Error here) is libhdf5's and
//                               contained; any other fails the run (docs/security.md).
// Seed the corpus with small valid files (the tests write them) and their truncations.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace {

bool contained() {
  static const bool on = [] {
    const char* v = std::getenv("SEEGRASP_FUZZ_CONTAINED");
    return v != nullptr && std::strcmp(v, "1") == 0;
  }();
  return on;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace seegrasp::dataset;
  // Small limits keep each run fast; the checks themselves are what is being fuzzed.
  ReaderOptions options;
  options.cache_bytes = 1 << 20;
  options.max_image_side = 256;
  options.max_samples_per_demo = 1 << 12;
  options.max_demos = 1 << 10;
  options.max_chunk_bytes = 1 << 20;
  options.max_attribute_bytes = 1 << 16;
  options.isolate = contained();
  options.isolation_timeout_s = 5.0;  // below libFuzzer's -timeout: a hang is the checker's
  try {
    const Reader reader = Reader::from_memory(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.h5", options);
    audit_dataset(reader, {.threads = 1});  // every image, target, label and state
  } catch (const seegrasp::Error&) {
  } catch (const seegrasp::ConfigError&) {
  }
  return 0;
}
