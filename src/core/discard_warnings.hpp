#pragma once
// Internal to core: the checking child of run_in_child() drops warnings. It must not take the
// warning lock, which another thread of the parent may have held at the moment of the fork.
namespace seegrasp::detail {

void discard_warnings_in_this_process() noexcept;

}  // namespace seegrasp::detail
