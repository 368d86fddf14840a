#include <catch2/catch.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "config.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/protocol/checkpoint.hpp"
#include "run_command.hpp"
#include "run_directory.hpp"
#include "run_output_sink.hpp"
#include "run_session.hpp"
#include "temp_directory.hpp"

using grainpile::ConfigError;
using grainpile::app::checkResumeOptions;
using grainpile::app::resumeDirectory;
using grainpile::app::RunDirectoryOptions;
using grainpile::app::RunOptions;
using grainpile::test::TempDirectory;
using Catch::Matchers::Contains;
namespace run_files = grainpile::app::run_files;

namespace {

RunOptions resuming(const std::string& dir) {
  RunOptions options;
  options.resume = dir;
  return options;
}

}  // namespace

TEST_CASE("Resuming keeps the checkpoint's configuration: --set, a file and --preset are refused", "[apps]") {
  RunOptions set = resuming("out");
  set.sets = {"model.eta=0.5"};
  CHECK_THROWS_MATCHES(checkResumeOptions(set), ConfigError,
                       Catch::Matchers::Message("--set cannot be combined with --resume: a resumed run keeps the "
                                                "configuration of its checkpoint"));
  RunOptions file = resuming("out");
  file.configFile = "run.toml";
  CHECK_THROWS_WITH(checkResumeOptions(file), Contains("a configuration file cannot be combined with --resume"));
  RunOptions preset = resuming("out");
  preset.presetGiven = true;
  CHECK_THROWS_WITH(checkResumeOptions(preset), Contains("--preset cannot be combined with --resume"));
}

TEST_CASE("Resuming continues in its own directory: another --out and --force are refused", "[apps]") {
  RunOptions other = resuming("runs/a");
  other.out = "runs/b";
  other.outGiven = true;
  CHECK_THROWS_MATCHES(checkResumeOptions(other), ConfigError,
                       Catch::Matchers::Message("--out cannot differ from --resume: a run continues in its own directory"));
  RunOptions same = resuming("runs/a");
  same.out = "runs/a";
  same.outGiven = true;
  CHECK_NOTHROW(checkResumeOptions(same));
  RunOptions force = resuming("runs/a");
  force.force = true;
  CHECK_THROWS_MATCHES(checkResumeOptions(force), ConfigError,
                       Catch::Matchers::Message("--force cannot be combined with --resume"));
}

TEST_CASE("Without --resume, and with its defaults, nothing is refused", "[apps]") {
  RunOptions fresh;
  fresh.sets = {"model.eta=0.5"};
  fresh.configFile = "run.toml";
  fresh.presetGiven = true;
  fresh.force = true;
  fresh.outGiven = true;
  CHECK_NOTHROW(checkResumeOptions(fresh));
  // The default --out ("grainpile-out"), not given, does not count as another directory.
  CHECK_NOTHROW(checkResumeOptions(resuming("runs/a")));
}

TEST_CASE("Resuming refuses a directory that is not a grainpile run, touching nothing", "[apps]") {
  TempDirectory dir("resume");
  const RunDirectoryOptions options;
  CHECK_THROWS_MATCHES(resumeDirectory(dir.path() / "absent", options), ConfigError,
                       Catch::Matchers::Message("--resume " + (dir.path() / "absent").string() + ": no such directory"));
  // No marker: a directory of someone else's files.
  dir.write(run_files::kSummary, R"({"status": "interrupted", "config": {}})");
  CHECK_THROWS_WITH(resumeDirectory(dir.path(), options), Contains("not a grainpile run directory"));
  // A marker, but summary.json is not JSON or has no configuration.
  dir.write(run_files::kMarker, "grainpile run directory\n");
  dir.write(run_files::kSummary, "{");
  CHECK_THROWS_WITH(resumeDirectory(dir.path(), options), Contains("summary.json cannot be read"));
  dir.write(run_files::kSummary, R"({"status": "interrupted"})");
  CHECK_THROWS_WITH(resumeDirectory(dir.path(), options), Contains("summary.json has no configuration"));
  CHECK(grainpile::app::RunDirectory(dir.path()).readSummary() == nlohmann::json::parse(R"({"status": "interrupted"})"));
}

TEST_CASE("Resuming leaves a completed run alone", "[apps]") {
  TempDirectory dir("resume-done");
  dir.write(run_files::kMarker, "grainpile run directory\n");
  dir.write(run_files::kSummary, R"({"status": "completed", "config": {"seed": 1}})");
  const auto summary = resumeDirectory(dir.path(), RunDirectoryOptions{});
  CHECK_THAT(summary["result_line"].get<std::string>(), Contains("nothing to resume") && Contains("has completed"));
}

TEST_CASE("Resuming refuses a corrupted checkpoint and one of another configuration", "[apps]") {
  TempDirectory dir("resume-checkpoint");
  dir.write(run_files::kMarker, "grainpile run directory\n");
  dir.write(run_files::kSummary, R"({"status": "interrupted", "config": {"seed": 1}})");
  dir.write(run_files::kCheckpoint, "GPCHKPT\nnot a checkpoint");
  CHECK_THROWS_AS(resumeDirectory(dir.path(), RunDirectoryOptions{}), ConfigError);

  grainpile::protocol::Checkpoint other;
  other.version = grainpile::app::runVersionString();
  other.config = R"({"seed":2})";
  other.configHash = grainpile::protocol::fnv1a64(other.config.data(), other.config.size());
  grainpile::protocol::writeCheckpointFile(dir.path() / run_files::kCheckpoint, other);
  CHECK_THROWS_WITH(resumeDirectory(dir.path(), RunDirectoryOptions{}),
                    Contains("belongs to another configuration") && Contains("refusing to resume"));
}

TEST_CASE("A new run refuses an --out that is a file or holds files of something else", "[apps]") {
  TempDirectory dir("run-out");
  const grainpile::app::RunConfig config = grainpile::app::loadConfig("quick", std::nullopt, {});
  const auto file = dir.write("a-file", "x\n");
  CHECK_THROWS_MATCHES(grainpile::app::runToDirectory(config, file, RunDirectoryOptions{}), ConfigError,
                       Catch::Matchers::Message("--out " + file.string() + " exists and is not a directory"));
  const auto foreign = dir.write("other/notes.txt", "keep me\n");
  CHECK_THROWS_WITH(grainpile::app::runToDirectory(config, foreign.parent_path(), RunDirectoryOptions{}),
                    Contains("is not a grainpile run directory (use --force to overwrite)"));
  CHECK(std::filesystem::exists(foreign));  // refused before anything was removed
}
