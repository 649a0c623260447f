#pragma once
// A round's row as round.json, and the run's figure of success against round. Private to
// seegrasp::dagger (rounds.csv itself: dagger_run.hpp).
#include <filesystem>
#include <string>
#include <vector>

#include "run_files.hpp"
#include "seegrasp/dagger/dagger_run.hpp"

namespace seegrasp::dagger::detail {

// "dynamic:0.05" -> "dynamic_0p05": a column or file name without ':' or '.'.
std::string file_name(const ScenarioSpec& s);

Json row_json(const RoundRow& r, const std::vector<ScenarioSpec>& evaluation);
// Throws FormatError naming `path` when `j` is not a row of this run.
RoundRow row_from_json(const Json& j, const std::vector<ScenarioSpec>& evaluation,
                       const std::filesystem::path& path);

void write_figure(const std::filesystem::path& png, const std::vector<ScenarioSpec>& evaluation,
                  const std::vector<RoundRow>& rows);

}  // namespace seegrasp::dagger::detail
