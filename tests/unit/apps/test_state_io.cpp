#include <catch2/catch.hpp>

#include <sstream>
#include <string>

#include "grainpile/core/error.hpp"
#include "grainpile/core/params.hpp"
#include "state_io.hpp"

using grainpile::ConfigError;
using Catch::Matchers::Contains;

namespace {

const std::string kComment = "# grainpile state box_width_m=0.02 time_s=0\n";
const std::string kHeader = "x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg\n";
const std::string kGrain = "0.005,0.004,0,0,0.001,4.4e-4\n";

/// The message readStateCsv throws for text.
std::string refusal(const std::string& text) {
  std::istringstream in(text);
  try {
    grainpile::app::readStateCsv(in, "s.csv", grainpile::GrainParams{}, 0.01);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("A state file names the line of a wrong header, a wrong width and a bad number", "[apps]") {
  CHECK(refusal(kComment + "x,y,vx,vy,r,m\n" + kGrain) ==
        "pile.initial_state: s.csv line 2: expected the header x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg");
  CHECK(refusal(kComment + kHeader + kGrain + "0.01,0.004,0,0,0.001\n") ==
        "pile.initial_state: s.csv line 4: expected 6 columns (got 5)");
  CHECK(refusal(kComment + kHeader + kGrain + kGrain + "0.01,0.004,0,0,0.001,4.4e-4,\n") ==
        "pile.initial_state: s.csv line 5: expected 6 columns (got 7)");
  CHECK(refusal(kComment + kHeader + "0.01,fast,0,0,0.001,4.4e-4\n") ==
        "pile.initial_state: s.csv line 3: column 2 is not a finite number (\"fast\")");
  CHECK(refusal(kComment + kHeader + "nan,0.004,0,0,0.001,4.4e-4\n") ==
        "pile.initial_state: s.csv line 3: column 1 is not a finite number (\"nan\")");
}

TEST_CASE("A state file needs its box width, its header and a grain", "[apps]") {
  CHECK(refusal("# grainpile state box_width_m=wide time_s=0\n" + kHeader + kGrain) ==
        "pile.initial_state: s.csv line 1: box_width_m must be a number > 0 (got \"wide\")");
  CHECK_THAT(refusal(kHeader + kGrain), Contains("has no \"# ... box_width_m=<L>\" line"));
  CHECK_THAT(refusal(kComment), Contains("has no header line"));
  CHECK_THAT(refusal(kComment + kHeader), Contains("at least 1 grain is needed (got 0)"));
  // One and two grains make an experiment (docs/user-guide.md "Experiments").
  CHECK(refusal(kComment + kHeader + kGrain).empty());
  CHECK(refusal(kComment + kHeader + kGrain + "0.012,0.004,0,0,0.001,4.4e-4\n").empty());
  CHECK_THAT(refusal(kComment + kHeader + kGrain + kGrain + "0.01,0.004,0,0,0.01,4.4e-4\n"),
             Contains("s.csv line 5: radius 0.01 m is not within [0.5, 2] x grain.radius"));
}
