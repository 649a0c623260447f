// Single-bit flips spread over a whole dataset file, with and without checksums. Labelled slow:
// each flip opens the damaged file in the checker process, which under the sanitizers costs
// time (tools/test.sh --sanitize leaves it out; the fuzzer drives the reader on damaged files).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>

#include "read_everything.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::everything;
using testing::file_bytes;
using testing::small_config;
using testing::TempDir;
using testing::WarningsCaught;
using testing::write_bytes;
using testing::write_dataset;

// Single-bit flips spread over the whole file: each is either refused or changes nothing the
// reader gives back. Without checksums the same sweep lets changed data through, so the sweep can
// tell the two apart.
TEST(DatasetBitFlips, NoSingleBitFlipChangesWhatTheReaderGivesBack) {
  TempDir dir_;
  const WriterConfig config_ = small_config(24, 1);
  const fs::path path_ = dir_ / "d.h5";
  write_dataset(path_, config_, 4, 6);
  const auto sweep = [&](const fs::path& clean, int flips) {
    const std::string reference = everything(Reader(clean));
    const std::string bytes = file_bytes(clean);
    const fs::path damaged = dir_ / "flipped.h5";
    Rng rng(2024);
    const bool show = std::getenv("SEEGRASP_SHOW_MESSAGES") != nullptr;
    const auto ull = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    int refused = 0, unchanged = 0, changed = 0;
    for (int k = 0; k < flips; ++k) {
      std::string copy = bytes;
      const std::uint64_t byte = rng.below(copy.size());
      copy[byte] = static_cast<char>(copy[byte] ^ (1 << rng.below(8)));
      write_bytes(damaged, copy);
      try {
        const Reader reader(damaged, {.isolation_timeout_s = 20});
        audit_dataset(reader, {.threads = 1});
        const bool same = everything(reader) == reference;
        (same ? unchanged : changed) += 1;
        if (!same && show) std::printf("  changed, not refused: byte %llu\n", ull(byte));
      } catch (const Error& e) {
        if (show) std::printf("  refused: byte %llu: %s\n", ull(byte), e.what());
        ++refused;
      }
    }
    return std::array<int, 3>{refused, unchanged, changed};
  };
  const auto with = sweep(path_, 100);
  EXPECT_EQ(with[2], 0) << with[0] << " refused, " << with[1] << " harmless";
  EXPECT_GT(with[0], 0);

  WarningsCaught quiet;  // the file without checksums warns at every open
  WriterConfig old = config_;
  old.checksums = false;
  write_dataset(dir_ / "old.h5", old, 4, 6);
  const auto without = sweep(dir_ / "old.h5", 60);
  EXPECT_GT(without[2], 0) << "no flip went unnoticed without checksums either: the sweep "
                              "cannot tell a checksummed file from one without";
}

}  // namespace
}  // namespace seegrasp::dataset
