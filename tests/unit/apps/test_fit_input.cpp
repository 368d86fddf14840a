#include <catch2/catch.hpp>

#include <string>

#include "fit_input.hpp"
#include "grainpile/core/error.hpp"
#include "temp_directory.hpp"

using grainpile::ConfigError;
using grainpile::app::fit::FitArguments;
using grainpile::app::fit::readSampleTable;
using grainpile::app::fit::selectRows;
using grainpile::test::TempDirectory;
using Catch::Matchers::Contains;

TEST_CASE("fit reads s from a header row, or one number per line without one", "[apps]") {
  TempDirectory dir("fit");
  const auto headed = readSampleTable(dir.write("h.csv", "# c\ngrain,s,x\n1,1e-3,a\n2,2e-3,b\n").string(), "");
  CHECK(headed.column == "s");
  CHECK(headed.s == std::vector<double>{1e-3, 2e-3});
  CHECK(headed.line == std::vector<std::size_t>{3, 4});
  CHECK(headed.tilt.empty());
  const auto plain = readSampleTable(dir.write("p.txt", "1e-3\n\n3e-3\n").string(), "");
  CHECK(plain.column.empty());
  CHECK(plain.s == std::vector<double>{1e-3, 3e-3});
  const auto named = readSampleTable(dir.write("n.csv", "a,s_m\n0,4e-3\n").string(), "a");
  CHECK(named.column == "a");
  CHECK(named.s == std::vector<double>{0.0});
}

TEST_CASE("fit names the file and line of a negative s, a bad cell and a missing column", "[apps]") {
  TempDirectory dir("fit-bad");
  const std::string negative = dir.write("neg.csv", "s\n1e-3\n-2e-3\n").string();
  CHECK_THROWS_MATCHES(readSampleTable(negative, ""), ConfigError,
                       Catch::Matchers::Message(negative + ":3: displacement s must be >= 0 m (got -2e-3)"));
  const std::string text = dir.write("t.csv", "s\n1e-3\nabc\n").string();
  CHECK_THROWS_MATCHES(readSampleTable(text, ""), ConfigError,
                       Catch::Matchers::Message(text + ":3: column 's': 'abc' is not a number"));
  const std::string headed = dir.write("h.csv", "grain,size\n1,2\n").string();
  CHECK_THROWS_MATCHES(readSampleTable(headed, ""), ConfigError,
                       Catch::Matchers::Message(headed + ":1: no column 's' or 's_m' in the header (columns: grain, size)"));
  const std::string plain = dir.write("p.txt", "1e-3\n").string();
  CHECK_THROWS_WITH(readSampleTable(plain, "s"), Contains("has no header row, so --column 's' cannot be found"));
  CHECK_THROWS_WITH(readSampleTable(dir.write("e.csv", "s\n").string(), ""), Contains("no samples"));
}

TEST_CASE("fit selects the largest tilt and its last sample time unless told otherwise", "[apps]") {
  TempDirectory dir("fit-select");
  const auto table = readSampleTable(dir.write("d.csv",
                                               "tilt_deg,time_s,grain,s_m\n"
                                               "16,0.025,1,1e-3\n"
                                               "17,0.0125,1,2e-3\n17,0.0125,2,3e-3\n"
                                               "17,0.025,1,4e-3\n")
                                         .string(),
                                     "");
  FitArguments args;
  const auto chosen = selectRows(table, args);
  CHECK(chosen.samples == std::vector<double>{4e-3});
  CHECK(chosen.text == "tilt_deg = 17 (largest of 2 tilts), time_s = 0.025 (last of 2 sample times): 1 of 4 rows");
  CHECK(chosen.description["tilt_rule"] == "largest");

  args.time = 0.01;  // the nearest sample time of tilt 17
  CHECK(selectRows(table, args).samples == std::vector<double>{2e-3, 3e-3});
  args.tilt = 16.0;
  args.time.reset();
  CHECK(selectRows(table, args).samples == std::vector<double>{1e-3});
  args.tilt = 12.0;
  CHECK_THROWS_WITH(selectRows(table, args), Contains("no rows with tilt_deg = 12") && Contains("tilts present: 16, 17"));

  const auto plain = readSampleTable(dir.write("p.txt", "1e-3\n").string(), "");
  FitArguments withTilt;
  withTilt.tilt = 17.0;
  CHECK_THROWS_WITH(selectRows(plain, withTilt), Contains("--tilt needs a tilt_deg column"));
}
