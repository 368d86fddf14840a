// Integers of the configuration and the command line, read exactly: past 64 bits or outside
// the key's range they are refused, never wrapped or capped (issue 18); the seed range of an
// ensemble and the run's size budget.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>

#include "config.hpp"
#include "config_schema.hpp"
#include "grainpile/core/error.hpp"

using namespace grainpile;
using namespace grainpile::app;

TEST_CASE("parseInteger reads 64-bit integers exactly and refuses what does not fit", "[apps]") {
  CHECK(parseInteger("0") == std::int64_t(0));
  CHECK(parseInteger("-1") == std::int64_t(-1));
  CHECK(parseInteger("4294967297") == std::int64_t(4294967297LL));
  CHECK(parseInteger("9223372036854775807") == INT64_MAX);
  CHECK(parseInteger("-9223372036854775808") == INT64_MIN);
  CHECK(parseInteger("1_000") == std::int64_t(1000));
  CHECK(parseInteger("0x7fffffffffffffff") == INT64_MAX);
  CHECK_FALSE(parseInteger("9223372036854775808"));   // 2^63
  CHECK_FALSE(parseInteger("18446744073709551615"));  // 2^64 - 1
  CHECK_FALSE(parseInteger("1180591620717411303424")); // 2^70
  CHECK_FALSE(parseInteger("-9223372036854775809"));
  CHECK_FALSE(parseInteger("0xffffffffffffffff"));
  CHECK_FALSE(parseInteger(""));
  CHECK_FALSE(parseInteger("-"));
  CHECK_FALSE(parseInteger("12a"));
  CHECK_FALSE(parseInteger("1__0"));
  CHECK_FALSE(parseInteger("1.5"));
}

TEST_CASE("integer keys are read exactly: no wrap past 32 or 64 bits", "[apps]") {
  auto message = [](const std::string& set) {
    try {
      loadConfig("quick", std::nullopt, {set});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(message("seed=9223372036854775808") == "seed must be in [0, 9223372036854775807] (got 9223372036854775808, past 64 bits)");
  CHECK(message("seed=18446744073709551615") == "seed must be in [0, 9223372036854775807] (got 18446744073709551615, past 64 bits)");
  CHECK(message("seed=-1") == "seed must be in [0, 9223372036854775807] (got -1)");
  CHECK(message("integrator.threads=4294967297") == "integrator.threads must be 1 or 2 (got 4294967297)");
  CHECK(message("observe.roughness_snapshots=4294967297") == "observe.roughness_snapshots must be in [2, 1000] (got 4294967297)");
  CHECK(message("pile.layers=[4294967336, 39]") == "pile.layers must be at least 1 layer, each in [3, 100000] grains (got 4294967336)");
  const RunConfig largest = loadConfig("quick", std::nullopt, {"seed=9223372036854775807"});
  CHECK(largest.seed == std::uint64_t(INT64_MAX));
  CHECK(largest.resolved["seed"].get<std::int64_t>() == INT64_MAX);
}

TEST_CASE("integerOption names the option and its range", "[apps]") {
  CHECK(integerOption("--seeds", "3", 1, 100000) == 3);
  CHECK_THROWS_WITH(integerOption("--seeds", "-1", 1, 100000), "--seeds must be an integer in [1, 100000] (got -1)");
  CHECK_THROWS_WITH(integerOption("--seeds", "99999999999", 1, 100000),
                    "--seeds must be an integer in [1, 100000] (got 99999999999)");
  CHECK_THROWS_WITH(integerOption("--seed0", "18446744073709551615", 0, kMaxSeed),
                    "--seed0 must be an integer in [0, 9223372036854775807] (got 18446744073709551615)");
}

TEST_CASE("checkSeedRange: the last seed must not pass 2^63 - 1", "[apps]") {
  CHECK_NOTHROW(checkSeedRange(0, 1));
  CHECK_NOTHROW(checkSeedRange(kMaxSeed, 1));
  CHECK_NOTHROW(checkSeedRange(kMaxSeed - 9, 10));
  CHECK_THROWS_AS(checkSeedRange(kMaxSeed - 9, 11), ConfigError);
  CHECK_THROWS_WITH(checkSeedRange(kMaxSeed, 2),
                    "--seed0 + --seeds - 1 must be <= 9223372036854775807 (the largest seed; got --seed0 "
                    "9223372036854775807 and --seeds 2)");
  CHECK_THROWS_AS(checkSeedRange(1, 0), ConfigError);
  CHECK_THROWS_AS(checkSeedRange(-1, 1), ConfigError);
  CHECK_THROWS_AS(checkSeedRange(2, INT64_MAX), ConfigError);
}

TEST_CASE("checkBudget refuses a run past its size budget and names the keys and the flag", "[apps]") {
  for (const std::string& preset : {"quick", "paper-A", "paper-A-eta0.5", "paper-B"})
    CHECK_NOTHROW(checkBudget(loadConfig(preset, std::nullopt, {}), "--allow-large"));
  const RunConfig rows = loadConfig("quick", std::nullopt, {"protocol.check_interval=1e-8"});
  CHECK_THROWS_WITH(checkBudget(rows, "--allow-large"),
                    Catch::Contains("energy rows per tilt") && Catch::Contains("protocol.check_interval") &&
                        Catch::Contains("--allow-large"));
}
