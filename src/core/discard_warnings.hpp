#pragma once
// Internal to core: a checking helper (run_as_helper) drops warnings; what it found comes back
// as its report, and its warnings would repeat the caller's own on the same input.
namespace seegrasp::detail {

void discard_warnings_in_this_process() noexcept;

}  // namespace seegrasp::detail
