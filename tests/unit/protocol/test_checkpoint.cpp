#include <catch2/catch.hpp>

#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "grainpile/core/error.hpp"
#include "grainpile/protocol/checkpoint.hpp"

using namespace grainpile;
using namespace grainpile::protocol;
namespace fs = std::filesystem;

namespace {

State makeState(std::size_t grains, std::size_t aux, double seed) {
  State s(grains, aux);
  for (std::size_t k = 0; k < s.size(); ++k) s.values[k] = seed + 1e-3 * double(k) + 1e-17 * double(k * k);
  s.time = seed * 0.1;
  return s;
}

TiltResult makeTilt(double deg) {
  TiltResult t;
  t.tiltDeg = deg;
  t.duration = 0.123456789012345;
  t.arrested = true;
  t.onset = deg > 20;
  t.onsetTime = 0.0713;
  t.roughnessMinima = {0.01, 0.02, 1.0 / 3.0};
  t.roughnessMinimumTime = 0.02;
  t.roughnessMinimumValue = 1.5e-5;
  t.hasRoughnessMinimum = true;
  t.minimumW = {true, 0.0725, 1.2e-3, 3.5e-7, 1.0e-7, 40, 31};
  t.minimumSurface.candidates = 12;  // none found: NaN fields
  t.surfaceGrains = 39;
  t.topLayerGrains = 118;
  t.surfaceRule = observe::SurfaceRule::Geometric;
  t.finalKineticEnergy = 2.5e-9;
  t.work = {12345, 12346, 7};
  t.wallSeconds = 0.5;
  return t;
}

/// A checkpoint in the middle of a tilt, every field set to something recognisable.
Checkpoint sample() {
  Checkpoint c;
  c.version = "9.9.9 (test)";
  c.config = R"({"seed":3,"model":{"eta":0.95}})";
  c.configHash = fnv1a64(c.config.data(), c.config.size());
  c.pileHash = 0x0123456789abcdefull;
  c.outputs = {{"energies.csv", 1234}, {"tilts.csv", 99}};
  ProtocolState& ps = c.protocol;
  ps.stage = Stage::InTilt;
  ps.completedTilts = 2;
  ps.chunks = 41;
  ps.arrestChecks = 40;
  ps.checkpoints = 4;
  ps.restarts = 2;
  ps.integrator.integers = {1, 8200, 0};
  ps.integrator.reals = {0.0, 0.0164, 0.016402, -0.0, 1e-300};
  ps.state = makeState(5, 1, 1.0);
  ps.state.values[3] = -0.0;
  ps.state.values[4] = std::numeric_limits<double>::denorm_min();
  ps.energyBudget = 3.25e-3;
  ps.pendingQuench = 0.0417;
  ps.tilt.start = makeState(5, 0, 2.0);
  ps.tilt.sets.surface = {1, 3, 4};
  ps.tilt.sets.topLayers = {0, 1, 2, 3, 4};
  ps.tilt.sets.rule = observe::SurfaceRule::Geometric;
  ps.tilt.tEnd = 0.0913;
  ps.tilt.displacement = {4, {0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}, {1e-6, 2e-6, 3e-6}};
  ps.tilt.roughness = {33, 32, std::vector<double>(50, 0.75), {}};
  for (int k = 1; k <= 32; ++k)
    ps.tilt.roughness.samples.push_back({0.00125 * k, k < 10 ? std::numeric_limits<double>::quiet_NaN() : 1e-3 + 1e-9 * k,
                                         2e-6 / k});
  ps.tilt.result = makeTilt(26.0);
  ps.result.settle = {0.181, true, 3.1e-10, {90500, 90501, 0}, 1.05};
  ps.result.tilts = {makeTilt(22.0), makeTilt(24.0)};
  ps.result.tilts[1].quenchBefore = 0.125;
  ps.result.avalanche = false;
  ps.result.work = {1, 2, 3};
  ps.result.wallSeconds = 7.5;
  return c;
}

void requireSameBits(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) REQUIRE(std::bit_cast<std::uint64_t>(a[k]) == std::bit_cast<std::uint64_t>(b[k]));
}

std::string messageOf(const std::string& bytes, const std::string& version = "9.9.9 (test)") {
  try {
    decodeCheckpoint(bytes, version, "ck.bin");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

/// Rewrites the CRC so that only the payload's content is wrong.
void fixCrc(std::string& bytes) {
  const std::uint32_t crc = crc32(bytes.data(), bytes.size() - 4);
  for (int k = 0; k < 4; ++k) bytes[bytes.size() - 4 + std::size_t(k)] = char((crc >> (8 * k)) & 0xFF);
}

}  // namespace

TEST_CASE("CRC-32 and FNV-1a 64 match their published check values", "[protocol]") {
  // Check values: CRC-32/ISO-HDLC of "123456789" is 0xCBF43926 (the catalogue of CRCs);
  // FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c (the FNV reference test vectors).
  REQUIRE(crc32("123456789", 9) == 0xCBF43926u);
  REQUIRE(fnv1a64("a", 1) == 0xaf63dc4c8601ec8cull);
  REQUIRE(fnv1a64("", 0) == 0xcbf29ce484222325ull);
}

TEST_CASE("A checkpoint round-trips every field bit for bit", "[protocol]") {
  const Checkpoint c = sample();
  const std::string bytes = encodeCheckpoint(c);
  REQUIRE(bytes.substr(0, 8) == "GPCHKPT\n");
  const Checkpoint d = decodeCheckpoint(bytes, c.version, "ck.bin");
  REQUIRE(encodeCheckpoint(d) == bytes);
  REQUIRE(d.config == c.config);
  REQUIRE(d.pileHash == c.pileHash);
  REQUIRE(d.outputs.size() == 2);
  REQUIRE(d.outputs[1].name == "tilts.csv");
  REQUIRE(d.outputs[1].bytes == 99);
  const ProtocolState& p = d.protocol;
  REQUIRE(p.stage == Stage::InTilt);
  REQUIRE(p.completedTilts == 2);
  REQUIRE(p.chunks == 41);
  REQUIRE(p.arrestChecks == 40);
  REQUIRE(p.checkpoints == 4);
  REQUIRE(p.restarts == 2);
  REQUIRE(p.integrator.integers == c.protocol.integrator.integers);
  requireSameBits(p.integrator.reals, c.protocol.integrator.reals);
  REQUIRE(p.state.grainCount == 5);
  REQUIRE(p.state.auxCount == 1);
  REQUIRE(p.state.time == c.protocol.state.time);
  requireSameBits(p.state.values, c.protocol.state.values);
  REQUIRE(std::signbit(p.state.values[3]));
  requireSameBits(p.tilt.start.values, c.protocol.tilt.start.values);
  REQUIRE(p.tilt.sets.surface == c.protocol.tilt.sets.surface);
  REQUIRE(p.tilt.sets.topLayers == c.protocol.tilt.sets.topLayers);
  REQUIRE(p.tilt.sets.rule == observe::SurfaceRule::Geometric);
  REQUIRE(p.tilt.tEnd == c.protocol.tilt.tEnd);
  REQUIRE(p.tilt.displacement.nextIndex == 4);
  requireSameBits(p.tilt.displacement.path, c.protocol.tilt.displacement.path);
  REQUIRE(p.tilt.roughness.nextIndex == 33);
  REQUIRE(p.tilt.roughness.stored == 32);
  requireSameBits(p.tilt.roughness.ring, c.protocol.tilt.roughness.ring);
  REQUIRE(p.tilt.roughness.samples.size() == 32);
  for (std::size_t k = 0; k < 32; ++k) {
    const auto &a = p.tilt.roughness.samples[k], &b = c.protocol.tilt.roughness.samples[k];
    requireSameBits({a.time, a.roughness, a.surfaceWidth}, {b.time, b.roughness, b.surfaceWidth});
  }
  const analysis::ProminentMinimum &w = p.tilt.result.minimumW, &surface = p.tilt.result.minimumSurface;
  REQUIRE((w.found && w.time == 0.0725 && w.value == 1.2e-3 && w.prominence == 3.5e-7 && w.breathing == 1.0e-7));
  REQUIRE((w.candidates == 40 && w.judged == 31));
  REQUIRE((!surface.found && std::isnan(surface.time) && surface.candidates == 12 && surface.judged == 0));
  REQUIRE(p.tilt.result.roughnessMinima == c.protocol.tilt.result.roughnessMinima);
  REQUIRE(p.tilt.result.onset);
  REQUIRE(p.tilt.result.work.rejectedSteps == 7);
  REQUIRE(p.result.settle.work.rhsEvaluations == 90501);
  REQUIRE(p.result.tilts.size() == 2);
  REQUIRE(p.result.tilts[1].tiltDeg == 24.0);
  REQUIRE(p.pendingQuench == 0.0417);
  REQUIRE(p.result.tilts[0].quenchBefore == 0.0);
  REQUIRE(p.result.tilts[1].quenchBefore == 0.125);
  REQUIRE(p.result.wallSeconds == 7.5);
}

TEST_CASE("A checkpoint with a wrong checksum, a cut or another format is refused", "[protocol]") {
  const std::string bytes = encodeCheckpoint(sample());
  SECTION("one flipped bit in the payload") {
    std::string bad = bytes;
    bad[bad.size() / 2] = char(bad[bad.size() / 2] ^ 0x10);
    REQUIRE_THAT(messageOf(bad), Catch::Contains("is corrupted: CRC-32"));
  }
  SECTION("a flipped bit in the stored CRC") {
    std::string bad = bytes;
    bad.back() = char(bad.back() ^ 1);
    REQUIRE_THAT(messageOf(bad), Catch::Contains("is corrupted"));
  }
  SECTION("truncated anywhere") {
    for (std::size_t keep : {std::size_t(0), std::size_t(7), std::size_t(23), bytes.size() / 2, bytes.size() - 1})
      REQUIRE_FALSE(messageOf(bytes.substr(0, keep)).empty());
    REQUIRE_THAT(messageOf(bytes.substr(0, bytes.size() / 2)), Catch::Contains("truncated"));
    REQUIRE_THAT(messageOf(bytes.substr(0, 5)), Catch::Contains("not a grainpile checkpoint"));
  }
  SECTION("another format number") {
    std::string bad = bytes;
    bad[8] = 3;  // the format before the quench
    REQUIRE_THAT(messageOf(bad), Catch::Contains("has format 3; this grainpile reads format 4 (an older format: start "
                                                 "the run again with this grainpile)"));
    bad[8] = 5;
    REQUIRE_THAT(messageOf(bad), Catch::Contains("has format 5; this grainpile reads format 4"));
  }
  SECTION("a configuration that does not match its hash, with a valid CRC") {
    std::string bad = bytes;
    const std::size_t at = bad.find("\"seed\":3");
    REQUIRE(at != std::string::npos);
    bad[at + 7] = '4';
    fixCrc(bad);
    REQUIRE_THAT(messageOf(bad), Catch::Contains("configuration does not match its configuration hash"));
  }
  SECTION("a length running past the end, with a valid CRC") {
    std::string bad = bytes;
    bad[20 + 7] = char(0x7f);  // the version string's length, top byte
    fixCrc(bad);
    REQUIRE_THAT(messageOf(bad), Catch::Contains("is malformed at byte"));
  }
}

TEST_CASE("A checkpoint from another program version is refused", "[protocol]") {
  const std::string bytes = encodeCheckpoint(sample());
  REQUIRE_THAT(messageOf(bytes, "0.1.0 (other)"),
               Catch::Contains("was written by grainpile 9.9.9 (test); this is grainpile 0.1.0 (other)"));
}

TEST_CASE("Checkpoint files are replaced atomically and the previous one is kept", "[protocol]") {
  const fs::path dir = fs::temp_directory_path() / ("grainpile-ckpt-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Checkpoint a = sample();
  Checkpoint b = sample();
  b.protocol.chunks = 42;
  writeCheckpointFile(dir / "checkpoint.bin", a, dir / "checkpoint.prev.bin");
  REQUIRE_FALSE(fs::exists(dir / "checkpoint.prev.bin"));
  writeCheckpointFile(dir / "checkpoint.bin", b, dir / "checkpoint.prev.bin");
  REQUIRE_FALSE(fs::exists(dir / "checkpoint.bin.tmp"));
  REQUIRE(readCheckpointFile(dir / "checkpoint.bin", a.version).protocol.chunks == 42);
  REQUIRE(readCheckpointFile(dir / "checkpoint.prev.bin", a.version).protocol.chunks == 41);
  // A torn file is refused; the previous one still reads.
  fs::resize_file(dir / "checkpoint.bin", fs::file_size(dir / "checkpoint.bin") - 10);
  REQUIRE_THROWS_AS(readCheckpointFile(dir / "checkpoint.bin", a.version), ConfigError);
  REQUIRE(readCheckpointFile(dir / "checkpoint.prev.bin", a.version).protocol.chunks == 41);
  fs::remove_all(dir);
}
