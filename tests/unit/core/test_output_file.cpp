#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include "../apps/temp_directory.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"

using namespace grainpile;
namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}
}  // namespace

TEST_CASE("OutputFile writes what an ofstream would, appends, and formats as an ostream", "[core]") {
  test::TempDirectory dir("output-file");
  const fs::path path = dir.path() / "t.csv";
  {
    OutputFile out(path, false);
    out << std::setprecision(12) << 0.1 << ',' << 42 << '\n';
    out.close();
  }
  {
    OutputFile out(path, true);
    out << std::string(100000, 'x') << '\n';  // more than the buffer
  }  // the destructor writes the rest
  CHECK(slurp(path) == "0.1,42\n" + std::string(100000, 'x') + "\n");
}

TEST_CASE("OutputFile reports a full disk at the flush that hits it, naming the file", "[core]") {
  if (!fs::exists("/dev/full")) return;  // nothing to test without it
  OutputFile out("/dev/full", true);
  out << "a line\n";
  try {
    out.flush();
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "cannot write /dev/full: No space left on device");
  }
  out.abandon();
}

TEST_CASE("OutputFile reports a full disk when its buffer fills", "[core]") {
  if (!fs::exists("/dev/full")) return;  // nothing to test without it
  OutputFile out("/dev/full", true);
  CHECK_THROWS_AS(out << std::string(200000, 'y'), Error);
  out.abandon();
}

TEST_CASE("writeFileAtomically leaves the previous file when the body fails", "[core]") {
  test::TempDirectory dir("atomic-file");
  const fs::path path = dir.path() / "summary.json";
  writeFileAtomically(path, [](std::ostream& out) { out << "first\n"; });
  CHECK(slurp(path) == "first\n");
  CHECK_THROWS_AS(writeFileAtomically(path, [](std::ostream& out) {
                    out << "second";
                    throw Error("cannot write summary.json.tmp: No space left on device");
                  }),
                  Error);
  CHECK(slurp(path) == "first\n");
  CHECK_FALSE(fs::exists(path.string() + ".tmp"));
  CHECK_THROWS_WITH(writeFileAtomically(dir.path() / "no" / "such", [](std::ostream&) {}),
                    Catch::Contains("cannot create") && Catch::Contains("no/such.tmp"));
}
