#pragma once
// Warnings: the library goes on with an assumption the caller should know about (a model file
// that does not record what it was trained for, a dataset without checksums). By default each
// one goes to stderr as "seegrasp: warning: <message>"; a program routes them into its own log
// (ROS 2's RCLCPP_WARN, a GUI) with set_warning_handler.
//
// Threading: both functions may be called from any thread. The handler runs under a lock, one
// message at a time, so it need not be thread-safe itself; it must not call warn().
// C++17 (reachable from the controller's headers).
#include <functional>
#include <string>

namespace seegrasp {

using WarningHandler = std::function<void(const std::string& message)>;

// Installs `handler` and returns the one it replaces. An empty handler restores the default
// (stderr).
WarningHandler set_warning_handler(WarningHandler handler);

// Hands `message` (one line, no trailing newline) to the handler. Never throws: a handler that
// throws is ignored for that message.
void warn(const std::string& message) noexcept;

}  // namespace seegrasp
