#include "ensemble_member.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "config.hpp"
#include "exit_code.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/protocol/checkpoint.hpp"
#include "run_directory.hpp"
#include "run_output_sink.hpp"
#include "run_session.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace grainpile::app {

namespace {

constexpr double kTiltMatchDeg = 1e-6;

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::optional<double> optionalNumber(const json& j, const std::string& key) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  return j[key].get<double>();
}

json optionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

/// The last "error: ..." line a child wrote, without the prefix; "" when there is none.
std::string lastErrorLine(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("error: ", 0) == 0) last = line.substr(7);
  return last;
}

fs::path logPath(const fs::path& memberDir) {
  return memberDir.parent_path() / (memberDir.filename().string() + ".log");
}

volatile std::sig_atomic_t gInterrupted = 0;
extern "C" void onInterrupt(int) { gInterrupted = 1; }

}  // namespace

json recordToJson(const MemberRecord& r) {
  return {{"index", r.index},
          {"status", r.status},
          {"error", r.error},
          {"theta_aval_deg", optionalJson(r.thetaAvalDeg)},
          {"t_aval_s", optionalJson(r.tAval)},
          {"t_W_s", optionalJson(r.tW)},
          {"tilt_below_deg", optionalJson(r.tiltBelowDeg)},
          {"time_below_s", optionalJson(r.timeBelow)},
          {"s_below_m", r.sBelow},
          {"time_after_s", optionalJson(r.timeAfter)},
          {"s_after_m", r.sAfter},
          {"ran_now", r.ranNow},
          {"wall_s", r.wallSeconds},
          {"rank", r.rank},
          {"host", r.host}};
}

MemberRecord recordFromJson(const json& j) {
  MemberRecord r;
  r.index = j.at("index").get<std::size_t>();
  r.status = j.at("status").get<std::string>();
  r.error = j.at("error").get<std::string>();
  r.thetaAvalDeg = optionalNumber(j, "theta_aval_deg");
  r.tAval = optionalNumber(j, "t_aval_s");
  r.tW = optionalNumber(j, "t_W_s");
  r.tiltBelowDeg = optionalNumber(j, "tilt_below_deg");
  r.timeBelow = optionalNumber(j, "time_below_s");
  r.sBelow = j.at("s_below_m").get<std::vector<double>>();
  r.timeAfter = optionalNumber(j, "time_after_s");
  r.sAfter = j.at("s_after_m").get<std::vector<double>>();
  r.ranNow = j.at("ran_now").get<bool>();
  r.wallSeconds = j.at("wall_s").get<double>();
  r.rank = j.at("rank").get<int>();
  r.host = j.at("host").get<std::string>();
  return r;
}

std::string memberStatus(const fs::path& dir) { return RunDirectory(dir).status(); }

void requireCompleteTables(const fs::path& dir, const json& summary) {
  const RunDirectory run(dir);
  // A run completed by this version records its tables' sizes in summary.json: they must be
  // exactly those. An earlier version's run: at least the sizes its last checkpoint recorded.
  const json* completed = summary.is_object() && summary.contains("table_bytes") ? &summary["table_bytes"] : nullptr;
  std::vector<protocol::OutputFileSize> recorded;
  if (!completed && fs::exists(run.file(run_files::kCheckpoint))) {
    try {
      recorded = protocol::readCheckpointFile(run.file(run_files::kCheckpoint), runVersionString()).outputs;
    } catch (const std::exception&) {
      // An unreadable checkpoint records nothing: the tables need only exist.
    }
  }
  for (const std::string& name : run_files::checkpointedTables()) {
    const fs::path path = run.file(name);
    if (!fs::is_regular_file(path)) throw Error(path.string() + " is missing");
    const std::uint64_t bytes = fs::file_size(path);
    if (completed) {
      if (!completed->is_object() || !completed->contains(name) || !(*completed)[name].is_number_unsigned())
        throw Error(run.file(run_files::kSummary).string() + " does not record the size of " + name);
      const std::uint64_t expected = (*completed)[name].get<std::uint64_t>();
      if (bytes != expected)
        throw Error(path.string() + " holds " + std::to_string(bytes) + " bytes, not the " + std::to_string(expected) +
                    " it had when the run completed (summary.json)");
      continue;
    }
    for (const auto& f : recorded)
      if (f.name == name && bytes < f.bytes)
        throw Error(path.string() + " holds " + std::to_string(bytes) + " bytes, fewer than the " +
                    std::to_string(f.bytes) + " its last checkpoint recorded");
  }
}

MemberRecord readMemberRecord(const fs::path& dir, std::size_t index) {
  const RunDirectory run(dir);
  const json summary = run.readSummary();
  MemberRecord r;
  r.index = index;
  r.status = summary.value("status", "");
  r.wallSeconds = summary.value("wall_s", 0.0);
  if (r.status == "failed") {
    r.error = summary.value("error", std::string("failed (no message in summary.json)"));
    return r;
  }
  if (r.status != "completed")
    throw Error(run.file(run_files::kSummary).string() + ": status is \"" + r.status + "\", not completed or failed");
  requireCompleteTables(dir, summary);
  r.thetaAvalDeg = optionalNumber(summary, "theta_aval_deg");
  r.tAval = optionalNumber(summary, "t_aval_s");
  r.tW = optionalNumber(summary, "t_W_at_aval_s");

  // Below onset: the highest tilt without onset.
  for (const json& t : summary.at("tilts")) {
    if (t.at("onset").get<bool>()) continue;
    const double tilt = t.at("tilt_deg").get<double>();
    if (!r.tiltBelowDeg || tilt > *r.tiltBelowDeg) r.tiltBelowDeg = tilt;
  }
  if (r.tiltBelowDeg) {
    const DisplacementRows grid = run.readDisplacements();
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < grid.s.size(); ++i)
      if (std::abs(grid.tiltDeg[i] - *r.tiltBelowDeg) <= kTiltMatchDeg) rows.push_back(i);
    for (const std::size_t i : rows)
      if (!r.timeBelow || grid.time[i] > *r.timeBelow) r.timeBelow = grid.time[i];
    for (const std::size_t i : rows)
      if (grid.time[i] == *r.timeBelow) r.sBelow.push_back(grid.s[i]);
  }
  // After onset: the surface grains' s at the end of the avalanche tilt.
  if (r.thetaAvalDeg) {
    const DisplacementRows events = run.readDisplacementEvents();
    for (std::size_t i = 0; i < events.s.size(); ++i) {
      if (events.tag[i] != "end" || std::abs(events.tiltDeg[i] - *r.thetaAvalDeg) > kTiltMatchDeg) continue;
      r.timeAfter = events.time[i];
      r.sAfter.push_back(events.s[i]);
    }
  }
  return r;
}

bool interruptRequested() { return gInterrupted != 0; }

void installInterruptHandlers() {
  struct sigaction action {};
  action.sa_handler = onInterrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);
}

MemberProcesses::MemberProcesses(fs::path self, const EnsembleSettings& settings, fs::path outDir,
                                 const EnsemblePlan& plan, int rank, std::string host)
    : self_(std::move(self)), outDir_(std::move(outDir)), settings_(settings), plan_(plan), rank_(rank),
      host_(std::move(host)) {}

void MemberProcesses::launch(std::size_t index) {
  const Member& m = plan_.members.at(index);
  const fs::path dir = outDir_ / m.directory;
  fs::create_directories(dir.parent_path());
  // A summary.json that is not "completed" belongs to an attempt that is being replaced.
  fs::remove(dir / run_files::kSummary);
  const fs::path log = logPath(dir);

  std::vector<std::string> args = {"grainpile", "ensemble-member"};
  if (settings_.configFile) args.push_back(*settings_.configFile);
  args.insert(args.end(), {"--preset", settings_.preset});
  for (const std::string& s : m.sets) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), {"--out", dir.string(), "--parent-pid", std::to_string(getpid())});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  // The child gets the default disposition of the signals this process catches.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, self_.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw Error("cannot start " + self_.string() + " for " + m.directory.string() + ": " + std::strerror(rc));
  children_.push_back({pid, index, now()});
}

std::vector<MemberRecord> MemberProcesses::reap() {
  std::vector<MemberRecord> done;
  for (std::size_t k = 0; k < children_.size();) {
    int status = 0;
    const pid_t r = waitpid(children_[k].pid, &status, WNOHANG);
    if (r == 0 || (r < 0 && errno == EINTR)) {
      ++k;
      continue;
    }
    const Child child = children_[k];
    children_.erase(children_.begin() + std::ptrdiff_t(k));
    if (r < 0) throw Error("waitpid failed for member " + std::to_string(child.index) + ": " + std::strerror(errno));
    done.push_back(finish(child.index, status, now() - child.started));
  }
  return done;
}

void MemberProcesses::terminateAll() {
  for (const Child& c : children_) kill(c.pid, SIGTERM);
  for (const Child& c : children_) {
    int status = 0;
    while (waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  children_.clear();
}

MemberRecord MemberProcesses::finish(std::size_t index, int waitStatus, double wallSeconds) const {
  const Member& m = plan_.members.at(index);
  const fs::path dir = outDir_ / m.directory;
  const std::string status = memberStatus(dir);
  MemberRecord r;
  if (status == "completed" || status == "failed") {
    try {
      r = readMemberRecord(dir, index);
    } catch (const Error& e) {
      r = MemberRecord{};
      r.status = "failed";
      r.error = std::string("cannot read the member's outputs: ") + e.what();
    }
  } else {
    std::ostringstream why;
    bool interrupted = false;
    if (WIFEXITED(waitStatus)) {
      why << "exited with code " << WEXITSTATUS(waitStatus);
    } else if (WIFSIGNALED(waitStatus)) {
      const int sig = WTERMSIG(waitStatus);
      interrupted = sig == SIGINT || sig == SIGTERM || sig == SIGHUP;
      why << "killed by signal " << sig << " (" << strsignal(sig) << ")";
    } else {
      why << "ended with wait status " << waitStatus;
    }
    const std::string message = lastErrorLine(logPath(dir));
    r.status = "failed";
    r.error = message.empty() ? why.str() : message + " (" + why.str() + ")";
    // A crash leaves "running": say "failed", so that a rerun needs --retry-failed. An
    // interrupted member stays "running" and is run again.
    if (status == "running" && !interrupted) {
      try {
        const RunDirectory run(dir);
        json summary = run.readSummary();
        summary["status"] = "failed";
        summary["error"] = r.error;
        run.writeSummary(summary);
      } catch (const std::exception&) {
        // The record says failed; the directory keeps what it had.
      }
    }
  }
  r.index = index;
  r.ranNow = true;
  r.wallSeconds = wallSeconds;
  r.rank = rank_;
  r.host = host_;
  return r;
}

namespace {

struct MemberOptions {
  std::optional<std::string> configFile;
  std::string preset = "quick";
  std::vector<std::string> sets;
  std::string out;
  long parentPid = 0;  ///< the ensemble process that started this member; 0: none
};

}  // namespace

void addEnsembleMemberCommand(CLI::App& app) {
  auto opt = std::make_shared<MemberOptions>();
  CLI::App* cmd = app.add_subcommand("ensemble-member", "one member of `grainpile ensemble` (internal)");
  cmd->group("");  // hidden from the help
  cmd->add_option("config", opt->configFile, "TOML configuration file");
  cmd->add_option("--preset", opt->preset, "built-in preset");
  cmd->add_option("--set", opt->sets, "override one key")->allow_extra_args(false);
  cmd->add_option("--out", opt->out, "member directory")->required();
  cmd->add_option("--parent-pid", opt->parentPid, "die with this parent process");
  cmd->callback([opt]() {
    if (opt->parentPid > 0) {
      // The member dies with the ensemble that started it; if that one is already gone (it
      // died before the prctl), the member is not started.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (long(getppid()) != opt->parentPid)
        throw Error("the ensemble process " + std::to_string(opt->parentPid) + " that started this member is gone");
    }
    const RunConfig config = loadConfig(opt->preset, opt->configFile, opt->sets);
    RunDirectoryOptions options;
    options.progress = false;
    // The ensemble replaces an attempt it does not count as completed; the member's lock
    // (RunLock) refuses a directory that another process still writes.
    options.force = true;
    const json summary = runToDirectory(config, fs::path(opt->out), options);
    std::cout << summary["result_line"].get<std::string>() << std::endl;
    setExitCode(0);
  });
}

}  // namespace grainpile::app
