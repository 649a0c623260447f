#pragma once
// What this process has used so far, for the reports of `seegrasp train`, `generate` and `bench`.
//
// Threading: safe from any thread.

namespace seegrasp {

// Peak resident memory of this process since it started, MiB (getrusage's ru_maxrss).
double peak_rss_mib();

}  // namespace seegrasp
