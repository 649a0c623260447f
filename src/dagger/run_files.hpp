#pragma once
// The DAgger run folder's JSON files, their size limits and the seeded streams of a round:
// shared by the round loop's files (dagger_run.cpp, run_identity.cpp, rounds_table.cpp,
// round_*.cpp). Private to seegrasp::dagger.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace seegrasp::dagger::detail {

using Json = nlohmann::ordered_json;

inline constexpr const char* kRunFormat = "seegrasp-dagger-run";
inline constexpr std::uintmax_t kMaxJsonBytes = std::uintmax_t{64} << 20;
inline constexpr std::uintmax_t kMaxModelBytes = std::uintmax_t{8} << 30;

double seconds_since(std::chrono::steady_clock::time_point t0);

// A number, or null for NaN and infinities (JSON has no such numbers); and back (null: NaN).
Json number(double v);
double number_of(const Json& j);

// Reads at most kMaxJsonBytes, bounded in nesting; throws FormatError naming the path.
Json read_json(const std::filesystem::path& path);
void write_json(const std::filesystem::path& path, const Json& j);  // atomically

// Streams of round k, each a fixed mix of the seed (so that none coincides with another).
std::uint64_t mix(std::uint64_t seed, std::uint64_t salt, int round);
inline constexpr std::uint64_t kRolloutSalt = 0x64616767722d726fULL;  // "daggr-ro"
inline constexpr std::uint64_t kTrainSalt = 0x64616767722d7472ULL;    // "daggr-tr"
inline constexpr std::uint64_t kSplitSalt = 0x64616767722d7370ULL;    // "daggr-sp"

}  // namespace seegrasp::dagger::detail
