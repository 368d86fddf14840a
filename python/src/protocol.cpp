// The tilt protocol: a run into a run directory (runToDirectory, as `grainpile run`), its
// resume, and an in-memory run that keeps the results and the displacement samples. Each
// releases the GIL; SIGINT (Ctrl-C) stops it at the end of the current chunk as it stops the
// command (a checkpoint, summary "interrupted") and raises KeyboardInterrupt.
#include <pybind11/stl.h>

#include <csignal>
#include <optional>

#include "common.hpp"
#include "config_schema.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"
#include "run_command.hpp"
#include "run_output_sink.hpp"
#include "run_session.hpp"

namespace grainpile::python {

namespace {

volatile std::sig_atomic_t gStopSignal = 0;

// C linkage, so a name of its own (apps/run_command.cpp has the command's).
extern "C" void grainpile_python_on_sigint(int sig) { gStopSignal = sig; }

/**
 * While alive, SIGINT sets the stop flag the run reads between chunks, in place of Python's
 * handler (which cannot run while the GIL is released). Only on the main thread and only
 * while Python's SIGINT handler is its default (KeyboardInterrupt); otherwise the run cannot
 * be stopped by a signal and Python handles SIGINT as it would.
 */
class SigintStop {
 public:
  SigintStop() {
    py::module_ threading = py::module_::import("threading"), signal = py::module_::import("signal");
    const bool mainThread = threading.attr("current_thread")().is(threading.attr("main_thread")());
    const bool defaultHandler = signal.attr("getsignal")(signal.attr("SIGINT")).is(signal.attr("default_int_handler"));
    if (!mainThread || !defaultHandler) return;
    gStopSignal = 0;
    struct sigaction action {};
    action.sa_handler = grainpile_python_on_sigint;
    sigemptyset(&action.sa_mask);
    installed_ = sigaction(SIGINT, &action, &old_) == 0;
  }
  ~SigintStop() {
    if (installed_) sigaction(SIGINT, &old_, nullptr);
  }
  SigintStop(const SigintStop&) = delete;
  SigintStop& operator=(const SigintStop&) = delete;
  const volatile std::sig_atomic_t* flag() const { return installed_ ? &gStopSignal : nullptr; }
  /// A SIGINT that came after the run's last chunk: handed to Python as if it had come now.
  void passOnLate() const {
    if (installed_ && gStopSignal != 0) PyErr_SetInterrupt();
  }

 private:
  bool installed_ = false;
  struct sigaction old_ {};
};

/// Keeps what a run measures in memory: the rows of displacements.csv,
/// displacement_events.csv, roughness.csv and energies.csv, and the states after settling,
/// at the onset and at the end.
class MemorySink final : public protocol::ProtocolSink {
 public:
  MemorySink(const volatile std::sig_atomic_t* stop, const protocol::ProtocolParams& params)
      : stop_(stop), params_(params) {}

  void onSettled(const protocol::SettleResult&, const State& s) override { settled = s; }
  void onDisplacements(double tiltDeg, double t, const std::string& tag, const std::vector<std::size_t>& grains,
                       const std::vector<double>& s) override {
    const bool grid = tag == "grid";
    Rows& rows = grid ? grid_ : events_;
    for (std::size_t k = 0; k < grains.size(); ++k) {
      rows.tilt.push_back(tiltDeg);
      rows.time.push_back(t);
      rows.grain.push_back(std::int64_t(grains[k]));
      rows.s.push_back(s[k]);
      if (!grid) eventTags_.push_back(tag);
    }
  }
  void onRoughness(double tiltDeg, double t, double w, double top) override {
    roughness_[0].push_back(tiltDeg), roughness_[1].push_back(t), roughness_[2].push_back(w), roughness_[3].push_back(top);
  }
  void onEnergy(double tiltDeg, double t, double kinetic, double potential, double z) override {
    energies_[0].push_back(tiltDeg), energies_[1].push_back(t), energies_[2].push_back(kinetic);
    energies_[3].push_back(potential), energies_[4].push_back(z);
  }
  void onOnset(double, const State& s) override { onset = s; }
  void onTiltEnd(const protocol::TiltResult&, const State& s) override { last = s; }
  void onCheckpoint(const protocol::ProtocolState& ps, CheckpointReason reason) override {
    if (reason == CheckpointReason::Interrupt) stoppedAt = app::describePosition(ps, params_);
  }
  bool stopRequested() override { return stop_ != nullptr && *stop_ != 0; }

  py::dict tables() const {
    py::dict out;
    py::dict grid, events, roughness, energies;
    grid["tilt_deg"] = copyOf(grid_.tilt), grid["time_s"] = copyOf(grid_.time);
    grid["grain"] = copyOf(grid_.grain), grid["s_m"] = copyOf(grid_.s);
    events["tilt_deg"] = copyOf(events_.tilt), events["time_s"] = copyOf(events_.time);
    events["tag"] = eventTags_;
    events["grain"] = copyOf(events_.grain), events["s_m"] = copyOf(events_.s);
    const char* rNames[] = {"tilt_deg", "time_s", "W_m", "top_width_m"};
    for (int k = 0; k < 4; ++k) roughness[rNames[k]] = copyOf(roughness_[k]);
    const char* eNames[] = {"tilt_deg", "time_s", "kinetic_J", "potential_J", "filtered_roughness_m"};
    for (int k = 0; k < 5; ++k) energies[eNames[k]] = copyOf(energies_[k]);
    out["displacements"] = grid;
    out["displacement_events"] = events;
    out["roughness"] = roughness;
    out["energies"] = energies;
    auto state = [](const std::optional<State>& s) { return s ? py::cast(*s) : py::object(py::none()); };
    out["settled_state"] = state(settled);
    out["onset_state"] = state(onset);
    out["final_state"] = state(last);
    return out;
  }

  std::optional<State> settled, onset, last;
  std::string stoppedAt;

 private:
  struct Rows {
    std::vector<double> tilt, time, s;
    std::vector<std::int64_t> grain;
  };
  const volatile std::sig_atomic_t* stop_;
  const protocol::ProtocolParams& params_;
  Rows grid_, events_;
  std::vector<std::string> eventTags_;
  std::vector<double> roughness_[4], energies_[5];
};

constexpr const char* kAllowLarge = "allow_large=True";

}  // namespace

void bindProtocol(py::module_& m) {
  m.def(
      "run",
      [](const Config& c, const std::string& out, bool force, bool progress, bool allowLarge) {
        if (!allowLarge) app::checkBudget(c.run, kAllowLarge);
        app::checkOutDirectory(out);
        app::RunDirectoryOptions options;
        options.progress = progress;
        options.force = force;
        SigintStop stop;
        options.stopSignal = stop.flag();
        nlohmann::json summary;
        {
          py::gil_scoped_release release;
          summary = app::runToDirectory(c.run, out, options);
        }
        stop.passOnLate();
        return toPython(summary);
      },
      py::arg("config"), py::arg("out"), py::arg("force") = false, py::arg("progress") = false,
      py::arg("allow_large") = false);
  m.def(
      "resume",
      [](const std::string& dir, bool progress) {
        app::RunDirectoryOptions options;
        options.progress = progress;
        SigintStop stop;
        options.stopSignal = stop.flag();
        nlohmann::json summary;
        {
          py::gil_scoped_release release;
          summary = app::resumeDirectory(dir, options);
        }
        stop.passOnLate();
        return toPython(summary);
      },
      py::arg("dir"), py::arg("progress") = false);
  m.def(
      "run_in_memory",
      [](const Config& c, bool allowLarge) {
        if (!allowLarge) app::checkBudget(c.run, kAllowLarge);
        const model::Pile pile = app::buildRunPile(c.run);
        protocol::TiltProtocol protocol(c.run.model, pile, c.run.protocol, c.run.observe, c.run.integrator);
        SigintStop stop;
        MemorySink sink(stop.flag(), c.run.protocol);
        protocol::RunResult result;
        {
          py::gil_scoped_release release;
          result = protocol.run(sink);
        }
        nlohmann::json results;
        app::fillResults(results, result);
        py::dict out = toPython(results).cast<py::dict>();
        out["interrupted"] = result.interrupted;
        out["grains"] = pile.grainCount();
        out["surface_rule"] = protocol.surfaceRule() == observe::SurfaceRule::Lattice ? "lattice" : "geometric";
        out["config"] = toPython(c.run.resolved);
        for (const auto& [k, v] : sink.tables()) out[k] = v;
        if (result.interrupted) {
          const std::string message = "interrupted by SIGINT at " + sink.stoppedAt +
                                      " (an in-memory run keeps no checkpoint; the results so far are in .results)";
          py::object exc = py::module_::import("builtins").attr("KeyboardInterrupt")(message);
          exc.attr("results") = out;
          PyErr_SetObject(PyExc_KeyboardInterrupt, exc.ptr());
          throw py::error_already_set();
        }
        stop.passOnLate();
        return out;
      },
      py::arg("config"), py::arg("allow_large") = false);
}

}  // namespace grainpile::python
