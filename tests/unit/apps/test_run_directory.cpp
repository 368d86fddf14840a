#include <catch2/catch.hpp>

#include <string>

#include "ensemble_member.hpp"
#include "grainpile/core/error.hpp"
#include "run_directory.hpp"
#include "temp_directory.hpp"

using grainpile::ConfigError;
using grainpile::Error;
using grainpile::app::RunDirectory;
using grainpile::test::TempDirectory;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;
namespace run_files = grainpile::app::run_files;

namespace {

/// A completed run as `grainpile run` leaves it, cut to what the readers look at: tilts 16
/// and 17 without onset, the avalanche at 18 deg.
void writeCompletedRun(const TempDirectory& dir) {
  dir.write(run_files::kMarker, "grainpile run directory\n");
  dir.write(run_files::kSummary, R"({"status": "completed", "wall_s": 2.5,
    "config": {"model": {"type": "B"}, "grain": {"radius": 0.001}},
    "theta_aval_deg": 18.0, "t_aval_s": 0.0375, "t_W_at_aval_s": 0.025,
    "tilts": [{"tilt_deg": 16.0, "onset": false}, {"tilt_deg": 17.0, "onset": false},
              {"tilt_deg": 18.0, "onset": true}]})");
  dir.write(run_files::kDisplacements,
            "# grainpile 0.1.0 (abc), seed 1, preset quick; configuration in summary.json\n"
            "tilt_deg,time_s,grain,s_m\n"
            "16,0.025,3,1e-5\n"
            "17,0.0125,3,2e-5\n17,0.0125,4,3e-5\n"
            "17,0.025,3,4e-5\n17,0.025,4,5e-5\n");
  dir.write(run_files::kDisplacementEvents,
            "# grainpile 0.1.0 (abc), seed 1, preset quick; configuration in summary.json\n"
            "tilt_deg,time_s,tag,grain,s_m\n"
            "18,0.0375,onset,3,1e-4\n"
            "18,0.05,end,3,2e-4\n18,0.05,end,4,3e-4\n");
  // The other tables of a completed run (a member is complete only with all of them).
  for (const char* name : {run_files::kDsd, run_files::kRoughness, run_files::kEnergies, run_files::kTilts,
                           run_files::kTrajectory})
    dir.write(name, "# grainpile 0.1.0 (abc), seed 1, preset quick; configuration in summary.json\n");
}

}  // namespace

TEST_CASE("The run-directory reader reads summary.json and the displacement tables", "[apps]") {
  TempDirectory dir("rundir");
  writeCompletedRun(dir);
  const RunDirectory run(dir.path());
  CHECK(run.hasMarker());
  CHECK(run.status() == "completed");
  CHECK(run.readSummary()["theta_aval_deg"] == 18.0);

  const auto grid = run.readDisplacements();
  REQUIRE(grid.s.size() == 5);
  CHECK(grid.tiltDeg[1] == 17.0);
  CHECK(grid.time[4] == 0.025);
  CHECK(grid.s[4] == 5e-5);
  CHECK(grid.tag[0].empty());

  const auto events = run.readDisplacementEvents();
  REQUIRE(events.s.size() == 3);
  CHECK(events.tag == std::vector<std::string>{"onset", "end", "end"});
}

TEST_CASE("A missing or unreadable summary.json gives no status and a message naming it", "[apps]") {
  TempDirectory dir("rundir-bad");
  const RunDirectory run(dir.path());
  CHECK_FALSE(run.hasMarker());
  CHECK(run.status().empty());
  CHECK_THROWS_WITH(run.readSummary(), Contains("cannot open") && Contains(run_files::kSummary));
  dir.write(run_files::kSummary, "{\"status\": ");
  CHECK(run.status().empty());
  CHECK_THROWS_WITH(run.readSummary(), Contains(run_files::kSummary) && Contains("not valid JSON"));
  dir.write(run_files::kDisplacements, "tilt_deg,time_s,grain\n16,0.025,3\n");
  CHECK_THROWS_WITH(run.readDisplacements(), Contains(":1: no column 's_m' (columns: tilt_deg, time_s, grain)"));
  dir.write(run_files::kDisplacements, "tilt_deg,time_s,grain,s_m\n16,0.025,3\n");
  CHECK_THROWS_WITH(run.readDisplacements(), Contains(":2: a row has 3 fields, the header 4"));
  dir.write(run_files::kDisplacementEvents, "tilt_deg,time_s,grain,s_m\n");
  CHECK_THROWS_WITH(run.readDisplacementEvents(), Contains("no column 'tag'"));
}

TEST_CASE("The bin width of a run comes from its summary: observe.bin_width, else 1.6 r or 2 r", "[apps]") {
  using grainpile::app::binWidthFromSummary;
  using nlohmann::json;
  // 2 r for model B and 1.6 r for model A (the paper's Fig. 3 and Fig. 1): products of
  // decimal constants, so compared within a few ulps.
  const auto b = binWidthFromSummary(json::parse(R"({"config": {"model": {"type": "B"}, "grain": {"radius": 0.001}}})"), "s");
  CHECK_THAT(b.width, WithinRel(0.002, 1e-15));
  CHECK(b.source == "2 r, model B from summary.json, r = 0.001 m from summary.json");
  const auto a = binWidthFromSummary(json::parse(R"({"config": {"grain": {"radius": 0.002}}})"), "s");
  CHECK_THAT(a.width, WithinRel(0.0032, 1e-15));
  CHECK(a.source == "1.6 r, model A (default), r = 0.002 m from summary.json");
  const auto recorded = binWidthFromSummary(
      json::parse(R"({"config": {"model": {"type": "A"}, "observe": {"bin_width": 0.003}}})"), "s");
  CHECK(recorded.width == 0.003);
  CHECK(recorded.source == "observe.bin_width from summary.json");
  CHECK_THAT(grainpile::app::defaultBinWidth().width, WithinRel(0.0016, 1e-15));

  CHECK_THROWS_MATCHES(binWidthFromSummary(json::parse(R"({"config": {"model": {"type": "C"}}})"), "s.json"),
                       ConfigError,
                       Catch::Matchers::Message("s.json: config.model.type must be \"A\" or \"B\" (got \"C\")"));
  CHECK_THROWS_WITH(binWidthFromSummary(json::parse(R"({"config": {"grain": {"radius": -1}}})"), "s.json"),
                    Contains("s.json: config.grain.radius") && Contains("> 0 m"));
  CHECK_THROWS_WITH(binWidthFromSummary(json::parse(R"({"config": {"observe": {"bin_width": 0}}})"), "s.json"),
                    Contains("s.json: config.observe.bin_width"));
}

TEST_CASE("An ensemble member's record takes tau's samples below and after onset from the tables", "[apps]") {
  TempDirectory dir("member");
  writeCompletedRun(dir);
  const auto r = grainpile::app::readMemberRecord(dir.path(), 7);
  CHECK(r.index == 7);
  CHECK(r.status == "completed");
  CHECK(r.wallSeconds == 2.5);
  CHECK(r.thetaAvalDeg == 18.0);
  CHECK(r.tAval == 0.0375);
  CHECK(r.tW == 0.025);
  // Below onset: the highest tilt without onset (17 deg) at its last sample time.
  CHECK(r.tiltBelowDeg == 17.0);
  CHECK(r.timeBelow == 0.025);
  CHECK(r.sBelow == std::vector<double>{4e-5, 5e-5});
  // After onset: the rows tagged "end" at Theta_aval.
  CHECK(r.timeAfter == 0.05);
  CHECK(r.sAfter == std::vector<double>{2e-4, 3e-4});
  CHECK(grainpile::app::memberStatus(dir.path()) == "completed");
  // A completed member without one of its tables is not complete.
  std::filesystem::remove(dir.path() / run_files::kEnergies);
  CHECK_THROWS_WITH(grainpile::app::readMemberRecord(dir.path(), 7), Contains("energies.csv is missing"));
}

TEST_CASE("A failed member is read from its summary alone, and a running one is refused", "[apps]") {
  TempDirectory dir("member-failed");
  dir.write(run_files::kSummary, R"({"status": "failed", "error": "blow-up at t = 1 s"})");
  const auto failed = grainpile::app::readMemberRecord(dir.path(), 0);
  CHECK(failed.status == "failed");
  CHECK(failed.error == "blow-up at t = 1 s");
  dir.write(run_files::kSummary, R"({"status": "running"})");
  CHECK_THROWS_AS(grainpile::app::readMemberRecord(dir.path(), 0), Error);
  CHECK_THROWS_WITH(grainpile::app::readMemberRecord(dir.path(), 0), Contains("not completed or failed"));
}
