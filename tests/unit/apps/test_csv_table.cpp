#include <catch2/catch.hpp>

#include <sstream>
#include <string>

#include "csv_table.hpp"
#include "grainpile/core/error.hpp"
#include "temp_directory.hpp"

using grainpile::ConfigError;
using grainpile::app::CsvTable;
using Catch::Matchers::Contains;

namespace {

CsvTable parse(const std::string& text, CsvTable::Options options = {}) {
  std::istringstream in(text);
  return CsvTable::parse(in, "t.csv", options);
}

}  // namespace

TEST_CASE("A CSV table skips comment and blank lines and keeps each row's line number", "[apps]") {
  const CsvTable table = parse("# grainpile 0.1.0, seed 1\n\ntilt_deg,time_s,s_m\n16,0.025,1e-3\r\n# note\n17,0.05,2e-3\n");
  REQUIRE(table.hasHeader());
  CHECK(table.header().number == 3);
  CHECK(table.header().fields == std::vector<std::string>{"tilt_deg", "time_s", "s_m"});
  REQUIRE(table.rowCount() == 2);
  CHECK(table.rows()[0].number == 4);
  CHECK(table.rows()[1].number == 6);
  REQUIRE(table.comments().size() == 2);
  CHECK(table.comments()[0].number == 1);
  CHECK(table.comments()[1].text == "# note");
  // Decimal text reads back exactly: the tables are written with 12 significant digits.
  CHECK(table.numbers("s_m") == std::vector<double>{1e-3, 2e-3});
  CHECK(table.number(1, table.column("tilt_deg")) == 17.0);
}

TEST_CASE("A missing column is named with the file, the header's line and the columns there", "[apps]") {
  const CsvTable table = parse("# c\ntilt_deg,s_m\n1,2\n");
  CHECK_FALSE(table.findColumn("time_s"));
  CHECK_THROWS_MATCHES(table.column("time_s"), ConfigError,
                       Catch::Matchers::Message("t.csv:2: no column 'time_s' (columns: tilt_deg, s_m)"));
}

TEST_CASE("A cell that is not a number names the file, the line and the column", "[apps]") {
  const CsvTable table = parse("s_m,tag\n1e-3,end\nabc,end\n+2e-3,end\ninf,end\n,end\n");
  CHECK(table.number(0, 0) == 1e-3);
  CHECK_THROWS_MATCHES(table.number(1, 0), ConfigError,
                       Catch::Matchers::Message("t.csv:3: column 's_m': 'abc' is not a number"));
  CHECK(table.number(2, 0) == 2e-3);  // a leading '+' is accepted
  CHECK_THROWS_MATCHES(table.number(3, 0), ConfigError,
                       Catch::Matchers::Message("t.csv:5: column 's_m': 'inf' is not a finite number"));
  CHECK_THROWS_WITH(table.number(4, 0), Contains("t.csv:6:") && Contains("'' is not a number"));
  CHECK_THROWS_WITH(table.numbers("s_m"), Contains("t.csv:3:"));
}

TEST_CASE("A short row and a row wider than the header are refused with their line", "[apps]") {
  const CsvTable table = parse("a,b,c\n1,2,3\n1,2\n1,2,3,\n");
  CHECK(table.rows()[2].fields.size() == 4);  // a trailing ',' ends in an empty field
  CHECK_THROWS_MATCHES(table.text(1, 2), ConfigError,
                       Catch::Matchers::Message("t.csv:3: expected at least 3 fields, got 2"));
  CHECK_THROWS_MATCHES(table.requireHeaderWidth(), ConfigError,
                       Catch::Matchers::Message("t.csv:3: a row has 2 fields, the header 3"));
}

TEST_CASE("Trimming strips blanks and one pair of quotes, and without it fields are kept as written", "[apps]") {
  const std::string text = "  # indented comment\n \"s\" , x \n 1e-3 ,\"a\"\n   \n";
  CsvTable::Options trim;
  trim.trim = true;
  const CsvTable trimmed = parse(text, trim);
  CHECK(trimmed.comments().size() == 1);
  CHECK(trimmed.header().fields == std::vector<std::string>{"s", "x"});
  REQUIRE(trimmed.rowCount() == 1);
  CHECK(trimmed.rows()[0].fields == std::vector<std::string>{"1e-3", "a"});

  const CsvTable raw = parse(text);
  CHECK(raw.comments().empty());  // "  #" does not start with '#'
  CHECK(raw.header().fields == std::vector<std::string>{"  # indented comment"});
  CHECK(raw.rowCount() == 3);     // the line of blanks is a row
}

TEST_CASE("A file with comments only has no header, and a missing file is named", "[apps]") {
  const CsvTable table = parse("# only\n\n");
  CHECK_FALSE(table.hasHeader());
  CHECK(table.rowCount() == 0);
  CHECK_THROWS_WITH(table.column("s"), Contains("t.csv: no header row"));

  grainpile::test::TempDirectory dir("csv");
  CHECK_THROWS_MATCHES(CsvTable::read(dir.path() / "nope.csv"), ConfigError,
                       Catch::Matchers::Message("cannot open '" + (dir.path() / "nope.csv").string() + "'"));
  const CsvTable read = CsvTable::read(dir.write("a.csv", "s\n1\n"));
  CHECK(read.name() == (dir.path() / "a.csv").string());
  CHECK(read.numbers("s") == std::vector<double>{1.0});
}
