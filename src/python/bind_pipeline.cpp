// seegrasp._pipeline: the CLI's commands run in this process (src/cli, seegrasp_cli_commands),
// so that seegrasp.generate/train/evaluate take the same options with the same defaults and
// write the same JSON as `seegrasp generate|train|eval` (seegrasp/_pipeline_api.py maps keyword
// arguments to the options).
//
// While a command runs: the GIL is released; SIGINT sets the commands' stop request (the
// library stops at its next step, episode or demonstration, leaving its files as documented) and
// the call raises KeyboardInterrupt; every progress report goes to the Python callback (at most
// every 0.1 s, and each Progress's last one), not to stderr.
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "command.hpp"
#include "errors.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "stop_request.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

extern "C" void on_interrupt(int signal) {
  cli::stop_signal().store(signal);
  cli::stop_requested().store(true);
}

// SIGINT -> the stop request for the lifetime of the object; Python's handler comes back after.
class InterruptToStopRequest {
 public:
  InterruptToStopRequest() {
    struct sigaction action = {};
    action.sa_handler = on_interrupt;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &old_);
  }
  ~InterruptToStopRequest() { sigaction(SIGINT, &old_, nullptr); }
  InterruptToStopRequest(const InterruptToStopRequest&) = delete;
  InterruptToStopRequest& operator=(const InterruptToStopRequest&) = delete;

 private:
  struct sigaction old_ = {};
};

// Forwards Progress reports to a Python callable. A callback that raises stops the command (the
// stop request) and its exception is raised when the command has returned.
class ProgressForwarder {
 public:
  explicit ProgressForwarder(py::object callback) : callback_(std::move(callback)) {
    if (callback_.is_none()) return;
    set_progress_observer([this](const ProgressEvent& e) { forward(e); });
  }
  ~ProgressForwarder() {
    if (!callback_.is_none()) set_progress_observer(nullptr);
  }
  ProgressForwarder(const ProgressForwarder&) = delete;
  ProgressForwarder& operator=(const ProgressForwarder&) = delete;

  // The callback's exception, if it raised (call with the GIL held).
  void rethrow() {
    if (error_) {
      std::optional<py::error_already_set> e = std::move(error_);
      error_.reset();
      throw std::move(*e);
    }
  }

 private:
  void forward(const ProgressEvent& e) {
    const auto now = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!e.final && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
    }
    py::gil_scoped_acquire gil;
    if (error_) return;
    try {
      py::dict event;
      event["label"] = std::string(e.label);
      event["done"] = e.done;
      event["total"] = e.total;
      event["unit"] = std::string(e.unit);
      event["status"] = std::string(e.status);
      event["elapsed_s"] = e.elapsed_s;
      event["final"] = e.final;
      callback_(event);
    } catch (py::error_already_set& err) {
      error_ = std::move(err);
      cli::stop_requested().store(true);
    }
  }

  py::object callback_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
  std::optional<py::error_already_set> error_;
};

// The stop request and the progress observer are the process's: one command at a time.
class OneCommandAtATime {
 public:
  OneCommandAtATime() {
    if (running().exchange(true)) {
      throw Error("seegrasp: another generate/train/evaluate is running in this process (one at "
                  "a time: Ctrl-C and progress reports are the process's)");
    }
  }
  ~OneCommandAtATime() { running().store(false); }
  OneCommandAtATime(const OneCommandAtATime&) = delete;
  OneCommandAtATime& operator=(const OneCommandAtATime&) = delete;

 private:
  static std::atomic<bool>& running() {
    static std::atomic<bool> flag{false};
    return flag;
  }
};

void run_command(const std::vector<std::string>& argv, py::object progress) {
  const OneCommandAtATime one;
  CLI::App app{"seegrasp"};
  app.require_subcommand(1);
  cli::add_commands(app);
  std::vector<std::string> reversed(argv.rbegin(), argv.rend());  // CLI11 takes them reversed

  ProgressForwarder forwarder(std::move(progress));
  cli::clear_stop_request();
  bool interrupted = false;
  std::string interrupt_message;
  std::optional<std::string> usage_error;
  {
    const InterruptToStopRequest interrupts;
    py::gil_scoped_release release;
    try {
      app.parse(reversed);
    } catch (const CLI::ParseError& e) {
      usage_error = e.what();
    } catch (const cli::Interrupted& e) {
      interrupted = true;
      interrupt_message = e.what();
    }
  }
  forwarder.rethrow();
  if (usage_error) throw_config_error(*usage_error);
  // A SIGINT that came too late to stop the command still means the user asked to stop.
  if (interrupted || cli::stop_signal().load() == SIGINT) {
    PyErr_SetString(PyExc_KeyboardInterrupt,
                    interrupted ? interrupt_message.c_str() : "interrupted");
    throw py::error_already_set();
  }
}

// The options of one command, for the Python wrappers' checks and the generated stubs.
py::list command_options(const std::string& command) {
  CLI::App app{"seegrasp"};
  cli::add_commands(app);
  CLI::App* sub = app.get_subcommand(command);
  py::list out;
  for (const CLI::Option* o : sub->get_options()) {
    if (o->get_lnames().empty() || o->get_lnames().front() == "help") continue;
    py::dict d;
    d["name"] = o->get_lnames().front();
    // A flag takes no value; an on/off setting (vocabulary.hpp) takes one or none.
    d["flag"] = o->get_expected_max() == 0;
    d["on_off"] = o->get_expected_min() == 0 && o->get_expected_max() == 1;
    d["required"] = o->get_required();
    d["type"] = o->get_type_name();
    d["help"] = o->get_description();
    d["hidden"] = o->get_group().empty();
    out.append(d);
  }
  return out;
}

}  // namespace

void bind_pipeline(py::module_& m) {
  m.def("run_command", &run_command, py::arg("argv"), py::arg("progress") = py::none(),
        "Runs one seegrasp CLI command in this process (argv without the program name).");
  m.def("command_options", &command_options, py::arg("command"));
  m.def("commands", [] {
    CLI::App app{"seegrasp"};
    cli::add_commands(app);
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
    return names;
  });
}

}  // namespace seegrasp::python
