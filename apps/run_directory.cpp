#include "run_directory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "grainpile/core/constants.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace grainpile::app {

namespace {

/// Grain radius assumed when the run does not say [m] (docs/physics.md, "The pile").
constexpr double kDefaultRadius = 1e-3;

/// summary[a][b] when it exists, else null.
const json* member(const json& summary, const char* a, const char* b) {
  if (!summary.is_object() || !summary.contains("config")) return nullptr;
  const json& config = summary["config"];
  if (!config.is_object() || !config.contains(a) || !config[a].is_object() || !config[a].contains(b)) return nullptr;
  return &config[a][b];
}

}  // namespace

const std::vector<std::string>& run_files::checkpointedTables() {
  static const std::vector<std::string> tables = {kDisplacements, kDisplacementEvents, kDsd,
                                                  kRoughness,     kEnergies,           kTilts,
                                                  kTrajectory};
  return tables;
}

bool RunDirectory::hasMarker() const { return fs::exists(dir_ / run_files::kMarker); }

bool RunDirectory::hasSummary() const { return fs::exists(dir_ / run_files::kSummary); }

json RunDirectory::readSummary() const {
  const fs::path path = dir_ / run_files::kSummary;
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot open '" + path.string() + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw ConfigError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

void RunDirectory::writeSummary(const json& summary) const {
  writeFileAtomically(dir_ / run_files::kSummary, [&](std::ostream& out) { out << std::setw(2) << summary << '\n'; });
}

std::string RunDirectory::status() const {
  if (!hasSummary()) return "";
  try {
    const json summary = readSummary();
    return summary.is_object() ? summary.value("status", "") : "";
  } catch (const json::exception&) {
    return "";
  } catch (const Error&) {
    return "";
  }
}

CsvTable RunDirectory::readTable(std::string_view name) const { return CsvTable::read(dir_ / name); }

DisplacementRows RunDirectory::readDisplacementTable(std::string_view name, bool tagged) const {
  const CsvTable table = readTable(name);
  table.requireHeaderWidth();
  DisplacementRows rows;
  rows.tiltDeg = table.numbers("tilt_deg");
  rows.time = table.numbers("time_s");
  rows.s = table.numbers("s_m");
  if (tagged) {
    const std::size_t tag = table.column("tag");
    for (std::size_t row = 0; row < table.rowCount(); ++row) rows.tag.push_back(table.text(row, tag));
  } else {
    rows.tag.assign(table.rowCount(), std::string());
  }
  return rows;
}

DisplacementRows RunDirectory::readDisplacements() const {
  return readDisplacementTable(run_files::kDisplacements, false);
}

DisplacementRows RunDirectory::readDisplacementEvents() const {
  return readDisplacementTable(run_files::kDisplacementEvents, true);
}

RunLock::RunLock(const fs::path& dir) {
  const fs::path path = dir / run_files::kLock;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error("cannot open " + path.string() + ": " + std::strerror(errno));
  int rc;
  while ((rc = ::flock(fd_, LOCK_EX | LOCK_NB)) < 0 && errno == EINTR) {
  }
  if (rc < 0) {
    const int err = errno;
    std::string holder;
    char buffer[32] = {};
    const ssize_t n = ::pread(fd_, buffer, sizeof buffer - 1, 0);
    for (ssize_t i = 0; i < n && buffer[i] >= '0' && buffer[i] <= '9'; ++i) holder += buffer[i];
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw Error("cannot lock " + path.string() + ": " + std::strerror(err));
    // The holder writes its PID right after taking the lock; it may not have yet.
    throw ConfigError(dir.string() + " is in use by grainpile process " + (holder.empty() ? "(PID not yet written)" : holder) +
                      " (" + run_files::kLock + ")");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != ssize_t(pid.size())) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw Error("cannot write " + path.string() + ": " + std::strerror(err));
  }
}

std::optional<std::string> RunLock::holder(const fs::path& dir) {
  const fs::path path = dir / run_files::kLock;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  int rc;
  while ((rc = ::flock(fd, LOCK_SH | LOCK_NB)) < 0 && errno == EINTR) {
  }
  std::optional<std::string> pid;
  if (rc < 0 && errno == EWOULDBLOCK) {
    char buffer[32] = {};
    const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
    std::string digits;
    for (ssize_t i = 0; i < n && buffer[i] >= '0' && buffer[i] <= '9'; ++i) digits += buffer[i];
    pid = digits.empty() ? "?" : digits;
  }
  ::close(fd);
  return pid;
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);
}

RunBinWidth defaultBinWidth() {
  std::ostringstream source;
  source << "default: " << kBinWidthRadiiModelA << " r (model A) with r = 1e-3 m";
  return {kBinWidthRadiiModelA * kDefaultRadius, source.str()};
}

RunBinWidth binWidthFromSummary(const json& summary, const std::string& name) {
  std::string model = "A";
  double radius = kDefaultRadius;
  bool modelGiven = false, radiusGiven = false;
  if (const json* type = member(summary, "model", "type"); type && type->is_string()) {
    model = type->get<std::string>();
    modelGiven = true;
  }
  if (const json* r = member(summary, "grain", "radius"); r && r->is_number()) {
    radius = r->get<double>();
    radiusGiven = true;
  }
  if (model != "A" && model != "B")
    throw ConfigError(name + ": config.model.type must be \"A\" or \"B\" (got \"" + model + "\")");
  requireParam(std::isfinite(radius) && radius > 0.0, name + ": config.grain.radius", radius, "> 0 m");
  const double radii = model == "A" ? kBinWidthRadiiModelA : kBinWidthRadiiModelB;
  RunBinWidth choice;
  // The run's own bin width, when it recorded one, is the one its dsd.csv used.
  if (const json* w = member(summary, "observe", "bin_width"); w && w->is_number()) {
    choice.width = w->get<double>();
    requireParam(std::isfinite(choice.width) && choice.width > 0.0, name + ": config.observe.bin_width",
                 choice.width, "> 0 m");
    choice.source = "observe.bin_width from summary.json";
    return choice;
  }
  choice.width = radii * radius;
  std::ostringstream source;
  source << radii << " r, model " << model << (modelGiven ? " from summary.json" : " (default)") << ", r = " << radius
         << " m" << (radiusGiven ? " from summary.json" : " (default)");
  choice.source = source.str();
  return choice;
}

}  // namespace grainpile::app
