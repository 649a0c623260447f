// libFuzzer entry for the dataset reader: the input is an HDF5 file image, opened in memory with
// HDF5's core driver, validated, and read completely, the way the library opens any file:
// first in a child process (ReaderOptions::isolate), then in this one. Any seegrasp::Error (or
// ConfigError) is the expected outcome for a malformed input; a crash in this process, a
// sanitizer report or another exception is a bug, libhdf5's crashes included (tools/fuzz.sh
// fails on them): a libhdf5 crash the child contains is an Error, one that gets past it is not.
// Seed the corpus with small valid files (the tests write them) and their truncations.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"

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
  options.isolation_timeout_s = 5.0;  // below libFuzzer's -timeout: a hang is the child's
  try {
    const Reader reader = Reader::from_memory(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.h5", options);
    audit_dataset(reader, {.threads = 1});  // every image, target, label and state
  } catch (const seegrasp::Error&) {
  } catch (const seegrasp::ConfigError&) {
  }
  return 0;
}
