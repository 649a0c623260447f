// `seegrasp inspect D.h5`: checks a dataset completely (every chunk decompressed) and prints its
// summary; `--json` prints it as JSON, `--contact-sheet out.png` draws sample images with labels.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "inspect.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"
#if defined(SEEGRASP_HAVE_REPORT)
#include "seegrasp/report/contact_sheet.hpp"
#endif

namespace seegrasp::cli {
namespace {

// [vx, vy, vz] are velocities, width is a distance.
// The velocity labels are m/s; the width label is the normalised opening itself (1 = open at
// the gripper's maximum, 0 = closed to the object's width: docs/expert.md), so it has no unit.
const char* action_unit(std::size_t a) { return a < 3 ? "m/s" : "(fraction)"; }

// What env_args says about itself: its seed and top-level keys, if it is a JSON object.
nlohmann::json env_args_summary(const std::string& env_args, const dataset::DatasetAudit& r) {
  nlohmann::json out = {{"bytes", r.env_args_bytes}, {"fnv1a64", r.env_args_digest}};
  const nlohmann::json parsed = nlohmann::json::parse(env_args, nullptr, false);
  if (parsed.is_discarded()) {
    out["json"] = false;
    return out;
  }
  out["json"] = true;
  if (parsed.is_object()) {
    nlohmann::json keys = nlohmann::json::array();
    for (const auto& item : parsed.items()) keys.push_back(item.key());
    out["keys"] = keys;
    if (parsed.contains("seed")) out["seed"] = parsed["seed"];
  }
  return out;
}

nlohmann::json to_json(const InspectOptions& options, const dataset::Reader& reader,
                       const dataset::DatasetAudit& r, double seconds) {
  nlohmann::json splits = nlohmann::json::object();
  for (const auto& s : r.splits) splits[s.name] = {{"demos", s.demos}, {"samples", s.samples}};
  nlohmann::json actions = nlohmann::json::array();
  for (std::size_t a = 0; a < r.actions.size(); ++a) {
    const auto& s = r.actions[a];
    actions.push_back({{"name", s.name},
                       {"unit", action_unit(a)},
                       {"limit_min", s.limit_min},
                       {"limit_max", s.limit_max},
                       {"label_min", s.min},
                       {"label_max", s.max},
                       {"label_mean", s.mean}});
  }
  nlohmann::json out = {
      {"file", options.file.string()},
      {"kind", "dataset"},
      {"ok", true},
      {"format", "seegrasp-dataset"},
      {"version", 1},
      {"demos", r.demos},
      {"samples", r.samples},
      {"samples_per_demo", {{"min", r.samples_per_demo_min}, {"max", r.samples_per_demo_max}}},
      {"image",
       {{"height", r.image.height}, {"width", r.image.width}, {"channels", r.image.channels}}},
      {"storage", r.storage},
      {"checksums",
       {{"every_chunk", r.without_checksum.empty()}, {"datasets_without", r.without_checksum}}},
      {"ball_radius_m", {{"min", r.ball_radius_min}, {"max", r.ball_radius_max}}},
      {"splits", splits},
      {"env_args", env_args_summary(reader.env_args(), r)},
      {"actions", actions},
      {"check_seconds", seconds}};
  if (!options.contact_sheet.empty()) out["contact_sheet"] = options.contact_sheet.string();
  return out;
}

void print_text(const InspectOptions& options, const dataset::Reader& reader,
                const dataset::DatasetAudit& r, double seconds) {
  std::printf("%s: seegrasp dataset v1, OK (every sample decompressed and checked in %.1f s)\n",
              options.file.c_str(), seconds);
  std::printf("  demos        %llu (%llu .. %llu samples each)\n",
              static_cast<unsigned long long>(r.demos),
              static_cast<unsigned long long>(r.samples_per_demo_min),
              static_cast<unsigned long long>(r.samples_per_demo_max));
  std::printf("  samples      %llu image pairs\n", static_cast<unsigned long long>(r.samples));
  std::printf("  images       %d x %d x %d (%s), uint8; %s\n", r.image.height, r.image.width,
              r.image.channels, r.image.channels == 3 ? "RGB" : "gray", r.storage.c_str());
  if (r.without_checksum.empty()) {
    std::printf("  checksums    Fletcher-32 on every chunk, verified; checksummed metadata\n");
  } else {
    std::string list;
    for (const auto& d : r.without_checksum) list += (list.empty() ? "" : ", ") + d;
    std::printf("  checksums    none on %s (damage there cannot be detected)\n", list.c_str());
  }
  std::printf("  ball radius  %.4f .. %.4f m\n", r.ball_radius_min, r.ball_radius_max);
  std::printf("  splits      ");
  for (std::size_t i = 0; i < r.splits.size(); ++i) {
    std::printf("%s %s %llu demo%s / %llu samples", i ? "," : "",
                shown_in_listing(r.splits[i].name, 60).c_str(),
                static_cast<unsigned long long>(r.splits[i].demos),
                r.splits[i].demos == 1 ? "" : "s",
                static_cast<unsigned long long>(r.splits[i].samples));
  }
  std::printf("\n");
  const nlohmann::json env = env_args_summary(reader.env_args(), r);
  std::printf("  env_args     %llu bytes, fnv1a64 %s",
              static_cast<unsigned long long>(r.env_args_bytes), r.env_args_digest.c_str());
  if (env.contains("seed")) {
    std::printf(", seed %s", shown_in_listing(env["seed"].dump(), 60).c_str());
  }
  if (env.contains("keys")) {
    std::string keys;
    std::size_t listed = 0;
    for (const auto& k : env["keys"]) {
      if (++listed > 24) {
        keys += ", ... (" + std::to_string(env["keys"].size()) + " keys)";
        break;
      }
      keys += (keys.empty() ? "" : ", ") + shown_in_listing(k.get<std::string>(), 60);
    }
    std::printf(" (keys: %s)", keys.c_str());
  } else if (!env["json"].get<bool>()) {
    std::printf(" (not JSON)");
  }
  std::printf("\n");
  std::printf(
      "  labels       normalised to [0, 1]: value = limit_min + label * (limit_max - limit_min)\n");
  std::printf("    %-8s %12s %12s %10s %10s %10s\n", "action", "limit min", "limit max",
              "label min", "label max", "label mean");
  for (std::size_t a = 0; a < r.actions.size(); ++a) {
    const auto& s = r.actions[a];
    char lo[32];
    char hi[32];
    std::snprintf(lo, sizeof lo, "%.4g %s", s.limit_min, action_unit(a));
    std::snprintf(hi, sizeof hi, "%.4g %s", s.limit_max, action_unit(a));
    std::printf("    %-8s %12s %12s %10.4f %10.4f %10.4f\n", shown_in_listing(s.name, 40).c_str(),
                lo, hi, s.min, s.max, s.mean);
  }
  if (!options.contact_sheet.empty()) {
    std::printf("  contact sheet written to %s\n", options.contact_sheet.c_str());
  }
}

}  // namespace

void inspect_dataset(const InspectOptions& options) {
  const dataset::Reader reader(options.file);
  const auto start = std::chrono::steady_clock::now();
  dataset::DatasetAudit report;
  {
    Progress progress("checking " + options.file.filename().string(), reader.total_samples(),
                      "samples");
    report = dataset::audit_dataset(
        reader, {.threads = 0,
                 .progress = [&](std::uint64_t done, std::uint64_t) { progress.update(done); }});
    progress.finish();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!options.contact_sheet.empty()) {
#if defined(SEEGRASP_HAVE_REPORT)
    report::write_contact_sheet(reader, options.contact_sheet,
                                {.samples = options.contact_sheet_samples});
#else
    throw Error("--contact-sheet needs the report module, not built (SEEGRASP_MODULES)");
#endif
  }
  if (!options.json.empty() &&
      write_inspect_json(options, to_json(options, reader, report, seconds).dump(2) + "\n")) {
    return;
  }
  print_text(options, reader, report, seconds);
}

}  // namespace seegrasp::cli
