// Measures what opening a dataset costs with and without the checker process
// (ReaderOptions::isolate), a full read of every chunk (audit_dataset, one thread, the
// checksums verified) and the content digest a resumed training compares. Not a test; run by hand on a file, e.g. the demo's dataset:
//   build/dataset_open_benchmark demo/dataset.h5 [repeats]
// Prints the median of `repeats` (default 5) runs of each, alternated so that both see the same
// load.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"

using namespace seegrasp;
using namespace seegrasp::dataset;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s FILE.h5 [repeats]\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  int repeats = 5;
  try {
    if (argc == 3) repeats = std::max(1, std::stoi(argv[2]));
  } catch (const std::exception&) {
    std::fprintf(stderr, "usage: %s FILE.h5 [repeats]: repeats must be a whole number\n", argv[0]);
    return 2;
  }
  try {
    std::vector<double> isolated, direct, audit, digest;
    for (int r = 0; r < repeats; ++r) {
      auto t = std::chrono::steady_clock::now();
      { const Reader reader(path, {.isolate = true}); }
      isolated.push_back(seconds_since(t));
      t = std::chrono::steady_clock::now();
      const Reader reader(path, {.isolate = false});
      direct.push_back(seconds_since(t));
      t = std::chrono::steady_clock::now();
      audit_dataset(reader, {.threads = 1});
      audit.push_back(seconds_since(t));
      t = std::chrono::steady_clock::now();
      (void)reader.content_digest();
      digest.push_back(seconds_since(t));
    }
    std::printf(
        "%s: open %.3f s with the checker process, %.3f s without (the check adds %.3f s); "
        "reading every chunk on one thread %.3f s; its content digest (resume check) %.3f s "
        "(median of %d)\n",
        path.c_str(), median(isolated), median(direct), median(isolated) - median(direct),
        median(audit), median(digest), repeats);
  } catch (const Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
