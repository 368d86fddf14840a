#include "grainpile/protocol/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"

namespace fs = std::filesystem;

namespace grainpile::protocol {

namespace {

constexpr char kMagic[8] = {'G', 'P', 'C', 'H', 'K', 'P', 'T', '\n'};
constexpr std::size_t kHeaderSize = 20;
constexpr std::size_t kTrailerSize = 4;

const std::array<std::uint32_t, 256>& crcTable() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

class Encoder {
 public:
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) out_.push_back(char((v >> (8 * k)) & 0xFFu));
  }
  void u64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) out_.push_back(char((v >> (8 * k)) & 0xFFu));
  }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void boolean(bool v) { u64(v ? 1 : 0); }
  void str(const std::string& s) {
    u64(s.size());
    out_ += s;
  }
  void f64s(const std::vector<double>& v) {
    u64(v.size());
    for (double x : v) f64(x);
  }
  void indices(const std::vector<std::size_t>& v) {
    u64(v.size());
    for (std::size_t x : v) u64(x);
  }
  void state(const State& s) {
    u64(s.grainCount);
    u64(s.auxCount);
    f64(s.time);
    f64s(s.values);
  }
  void stats(const integrate::IntegratorStats& w) {
    u64(w.steps);
    u64(w.rhsEvaluations);
    u64(w.rejectedSteps);
  }
  void minimum(const analysis::ProminentMinimum& m) {
    boolean(m.found);
    f64(m.time);
    f64(m.value);
    f64(m.prominence);
    f64(m.breathing);
    u64(m.candidates);
    u64(m.judged);
  }
  void roughnessRows(const std::vector<observe::RoughnessSample>& rows) {
    u64(rows.size());
    for (const observe::RoughnessSample& row : rows) {
      f64(row.time);
      f64(row.roughness);
      f64(row.surfaceWidth);
    }
  }
  void tilt(const TiltResult& r) {
    f64(r.tiltDeg);
    f64(r.duration);
    boolean(r.arrested);
    boolean(r.onset);
    f64(r.onsetTime);
    f64(r.commencementTime);
    boolean(r.commencementCrossed);
    f64s(r.roughnessMinima);
    f64(r.roughnessMinimumTime);
    f64(r.roughnessMinimumValue);
    boolean(r.hasRoughnessMinimum);
    minimum(r.minimumW);
    minimum(r.minimumSurface);
    u64(r.surfaceGrains);
    u64(r.topLayerGrains);
    u64(r.surfaceRule == observe::SurfaceRule::Lattice ? 0 : 1);
    f64(r.finalKineticEnergy);
    f64(r.startKineticEnergy);
    boolean(r.startedFromRest);
    f64(r.quenchBefore);
    stats(r.work);
    f64(r.wallSeconds);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Decoder {
 public:
  Decoder(std::string_view bytes, std::size_t offset, const std::string& name)
      : bytes_(bytes), pos_(offset), name_(name) {}

  std::uint64_t u64() {
    need(8, "an integer");
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= std::uint64_t(std::uint8_t(bytes_[pos_ + std::size_t(k)])) << (8 * k);
    pos_ += 8;
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
  bool boolean() {
    const std::uint64_t v = u64();
    if (v > 1) fail("a flag is neither 0 nor 1");
    return v == 1;
  }
  std::size_t count(std::size_t elementSize, const char* what) {
    const std::uint64_t n = u64();
    if (n > (bytes_.size() - pos_) / elementSize) fail(std::string("the length of ") + what + " runs past the end");
    return std::size_t(n);
  }
  std::string str(const char* what) {
    const std::size_t n = count(1, what);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  std::vector<double> f64s(const char* what) {
    const std::size_t n = count(8, what);
    std::vector<double> v(n);
    for (double& x : v) x = f64();
    return v;
  }
  std::vector<std::size_t> indices(const char* what) {
    const std::size_t n = count(8, what);
    std::vector<std::size_t> v(n);
    for (std::size_t& x : v) x = std::size_t(u64());
    return v;
  }
  State state(const char* what) {
    State s;
    const std::uint64_t grains = u64(), aux = u64();
    s.time = f64();
    s.values = f64s(what);
    if (grains > s.values.size() || aux > s.values.size() || 4 * grains + aux != s.values.size())
      fail(std::string(what) + " has " + std::to_string(s.values.size()) + " values, not 4 x grains + aux");
    s.grainCount = std::size_t(grains);
    s.auxCount = std::size_t(aux);
    return s;
  }
  integrate::IntegratorStats stats() {
    integrate::IntegratorStats w;
    w.steps = std::size_t(u64());
    w.rhsEvaluations = std::size_t(u64());
    w.rejectedSteps = std::size_t(u64());
    return w;
  }
  observe::SurfaceRule rule() {
    const std::uint64_t v = u64();
    if (v > 1) fail("unknown surface rule");
    return v == 0 ? observe::SurfaceRule::Lattice : observe::SurfaceRule::Geometric;
  }
  analysis::ProminentMinimum minimum() {
    analysis::ProminentMinimum m;
    m.found = boolean();
    m.time = f64();
    m.value = f64();
    m.prominence = f64();
    m.breathing = f64();
    m.candidates = std::size_t(u64());
    m.judged = std::size_t(u64());
    return m;
  }
  std::vector<observe::RoughnessSample> roughnessRows() {
    const std::size_t n = count(24, "the roughness rows");
    std::vector<observe::RoughnessSample> rows(n);
    for (observe::RoughnessSample& row : rows) {
      row.time = f64();
      row.roughness = f64();
      row.surfaceWidth = f64();
    }
    return rows;
  }
  TiltResult tilt() {
    TiltResult r;
    r.tiltDeg = f64();
    r.duration = f64();
    r.arrested = boolean();
    r.onset = boolean();
    r.onsetTime = f64();
    r.commencementTime = f64();
    r.commencementCrossed = boolean();
    r.roughnessMinima = f64s("the roughness minima");
    r.roughnessMinimumTime = f64();
    r.roughnessMinimumValue = f64();
    r.hasRoughnessMinimum = boolean();
    r.minimumW = minimum();
    r.minimumSurface = minimum();
    r.surfaceGrains = std::size_t(u64());
    r.topLayerGrains = std::size_t(u64());
    r.surfaceRule = rule();
    r.finalKineticEnergy = f64();
    r.startKineticEnergy = f64();
    r.startedFromRest = boolean();
    r.quenchBefore = f64();
    r.work = stats();
    r.wallSeconds = f64();
    return r;
  }
  std::size_t position() const { return pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw ConfigError("checkpoint " + name_ + " is malformed at byte " + std::to_string(pos_) + ": " + what);
  }

 private:
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - pos_ < n) fail(std::string("it ends inside ") + what);
  }
  std::string_view bytes_;
  std::size_t pos_;
  std::string name_;
};

std::uint32_t readU32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= std::uint32_t(std::uint8_t(b[at + std::size_t(k)])) << (8 * k);
  return v;
}

std::uint64_t readU64(std::string_view b, std::size_t at) {
  std::uint64_t v = 0;
  for (int k = 0; k < 8; ++k) v |= std::uint64_t(std::uint8_t(b[at + std::size_t(k)])) << (8 * k);
  return v;
}

std::string hex(std::uint64_t v, int digits) {
  std::ostringstream out;
  out << std::hex;
  out.width(digits);
  out.fill('0');
  out << v;
  return out.str();
}

[[noreturn]] void fileError(const std::string& what, const fs::path& path) {
  throw Error("checkpoint: cannot " + what + " " + path.string() + ": " + std::strerror(errno));
}

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size) {
  const auto& table = crcTable();
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint64_t fnv1a64(const void* data, std::size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::uint64_t pileHash(const model::Pile& pile) {
  Encoder e;
  e.f64(pile.boxWidth);
  e.f64s(pile.radius);
  e.f64s(pile.mass);
  e.u64(pile.layer.size());
  for (int l : pile.layer) e.u64(std::uint64_t(std::int64_t(l)));
  e.state(pile.initial);
  return fnv1a64(e.bytes().data(), e.bytes().size());
}

std::string encodeCheckpoint(const Checkpoint& c) {
  Encoder e;
  e.bytes().append(kMagic, sizeof kMagic);
  e.u32(kCheckpointFormat);
  e.u64(0);  // payload length, filled in below
  e.str(c.version);
  e.str(c.config);
  e.u64(c.configHash);
  e.u64(c.pileHash);
  e.u64(c.outputs.size());
  for (const OutputFileSize& f : c.outputs) {
    e.str(f.name);
    e.u64(f.bytes);
  }
  const ProtocolState& ps = c.protocol;
  e.u64(std::uint64_t(ps.stage));
  e.u64(ps.completedTilts);
  e.u64(ps.chunks);
  e.u64(ps.arrestChecks);
  e.u64(ps.checkpoints);
  e.u64(ps.restarts);
  e.state(ps.state);
  e.f64(ps.energyBudget);
  e.f64(ps.pendingQuench);
  e.u64(ps.integrator.integers.size());
  for (std::uint64_t v : ps.integrator.integers) e.u64(v);
  e.f64s(ps.integrator.reals);
  const TiltProgress& tp = ps.tilt;
  e.state(tp.start);
  e.indices(tp.sets.surface);
  e.indices(tp.sets.topLayers);
  e.u64(tp.sets.rule == observe::SurfaceRule::Lattice ? 0 : 1);
  e.f64(tp.tEnd);
  e.u64(tp.displacement.nextIndex);
  e.f64s(tp.displacement.lastX);
  e.f64s(tp.displacement.lastY);
  e.f64s(tp.displacement.path);
  e.u64(tp.roughness.nextIndex);
  e.u64(tp.roughness.stored);
  e.f64s(tp.roughness.ring);
  e.roughnessRows(tp.roughness.samples);
  e.tilt(tp.result);
  const RunResult& r = ps.result;
  e.f64(r.settle.duration);
  e.boolean(r.settle.arrested);
  e.f64(r.settle.kineticEnergy);
  e.stats(r.settle.work);
  e.f64(r.settle.wallSeconds);
  e.u64(r.settle.pile.grains);
  e.f64(r.settle.pile.boxWidthSigma);
  e.u64(std::uint64_t(r.settle.pile.layers));
  e.u64(r.settle.pile.topLayerGrains);
  e.f64(r.settle.pile.topLayerOccupancy);
  e.f64(r.settle.pile.packingFraction);
  e.u64(r.tilts.size());
  for (const TiltResult& t : r.tilts) e.tilt(t);
  e.boolean(r.avalanche);
  e.f64(r.avalancheTiltDeg);
  e.f64(r.avalancheTime);
  e.stats(r.work);
  e.f64(r.wallSeconds);

  std::string& bytes = e.bytes();
  const std::uint64_t payload = bytes.size() - kHeaderSize;
  for (int k = 0; k < 8; ++k) bytes[12 + std::size_t(k)] = char((payload >> (8 * k)) & 0xFFu);
  e.u32(crc32(bytes.data(), bytes.size()));
  return std::move(bytes);
}

Checkpoint decodeCheckpoint(std::string_view bytes, const std::string& expectedVersion,
                            const std::string& name) {
  auto refuse = [&](const std::string& why) -> void { throw ConfigError("checkpoint " + name + " " + why); };
  if (bytes.size() < kHeaderSize + kTrailerSize || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    refuse("is not a grainpile checkpoint (no GPCHKPT header; " + std::to_string(bytes.size()) + " bytes)");
  const std::uint32_t format = readU32(bytes, 8);
  if (format != kCheckpointFormat)
    refuse("has format " + std::to_string(format) + "; this grainpile reads format " +
           std::to_string(kCheckpointFormat) +
           (format < kCheckpointFormat ? " (an older format: start the run again with this grainpile)" : ""));
  const std::uint64_t payload = readU64(bytes, 12);
  const std::size_t available = bytes.size() - kHeaderSize - kTrailerSize;
  if (payload != available)
    refuse("is truncated or damaged: its header announces " + std::to_string(payload) +
           " payload bytes, the file holds " + std::to_string(available));
  const std::size_t end = kHeaderSize + available;
  const std::uint32_t stored = readU32(bytes, end);
  const std::uint32_t computed = crc32(bytes.data(), end);
  if (stored != computed)
    refuse("is corrupted: CRC-32 " + hex(computed, 8) + " of its contents differs from the stored " +
           hex(stored, 8));

  Decoder d(bytes.substr(0, end), kHeaderSize, name);
  Checkpoint c;
  c.version = d.str("the version");
  if (c.version != expectedVersion)
    refuse("was written by grainpile " + c.version + "; this is grainpile " + expectedVersion +
           " (a run can only be resumed by the version that started it)");
  c.config = d.str("the configuration");
  c.configHash = d.u64();
  if (c.configHash != fnv1a64(c.config.data(), c.config.size()))
    refuse("is corrupted: its configuration does not match its configuration hash");
  c.pileHash = d.u64();
  const std::size_t files = d.count(16, "the output file list");
  for (std::size_t k = 0; k < files; ++k) {
    OutputFileSize f;
    f.name = d.str("an output file name");
    f.bytes = d.u64();
    c.outputs.push_back(std::move(f));
  }
  ProtocolState& ps = c.protocol;
  const std::uint64_t stage = d.u64();
  if (stage > std::uint64_t(Stage::Quench)) d.fail("unknown stage " + std::to_string(stage));
  ps.stage = Stage(stage);
  ps.completedTilts = d.u64();
  ps.chunks = d.u64();
  ps.arrestChecks = d.u64();
  ps.checkpoints = d.u64();
  ps.restarts = d.u64();
  ps.state = d.state("the state");
  ps.energyBudget = d.f64();
  ps.pendingQuench = d.f64();
  ps.integrator.integers.resize(d.count(8, "the integrator's memory"));
  for (std::uint64_t& v : ps.integrator.integers) v = d.u64();
  ps.integrator.reals = d.f64s("the integrator's memory");
  TiltProgress& tp = ps.tilt;
  tp.start = d.state("the tilt's start state");
  tp.sets.surface = d.indices("the surface grains");
  tp.sets.topLayers = d.indices("the top-layer grains");
  tp.sets.rule = d.rule();
  tp.tEnd = d.f64();
  tp.displacement.nextIndex = d.u64();
  tp.displacement.lastX = d.f64s("the displacement observer");
  tp.displacement.lastY = d.f64s("the displacement observer");
  tp.displacement.path = d.f64s("the displacement observer");
  tp.roughness.nextIndex = d.u64();
  tp.roughness.stored = d.u64();
  tp.roughness.ring = d.f64s("the roughness ring");
  tp.roughness.samples = d.roughnessRows();
  tp.result = d.tilt();
  RunResult& r = ps.result;
  r.settle.duration = d.f64();
  r.settle.arrested = d.boolean();
  r.settle.kineticEnergy = d.f64();
  r.settle.work = d.stats();
  r.settle.wallSeconds = d.f64();
  r.settle.pile.grains = d.u64();
  r.settle.pile.boxWidthSigma = d.f64();
  r.settle.pile.layers = int(d.u64());
  r.settle.pile.topLayerGrains = d.u64();
  r.settle.pile.topLayerOccupancy = d.f64();
  r.settle.pile.packingFraction = d.f64();
  const std::size_t tilts = d.count(8, "the tilt results");
  for (std::size_t k = 0; k < tilts; ++k) r.tilts.push_back(d.tilt());
  r.avalanche = d.boolean();
  r.avalancheTiltDeg = d.f64();
  r.avalancheTime = d.f64();
  r.work = d.stats();
  r.wallSeconds = d.f64();
  if (d.position() != end) d.fail(std::to_string(end - d.position()) + " bytes follow the last field");
  return c;
}

void writeCheckpointFile(const fs::path& path, const Checkpoint& checkpoint, const fs::path& previous) {
  const std::string bytes = encodeCheckpoint(checkpoint);
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fileError("create", tmp);
  try {
    writeAllChecked(fd, bytes.data(), bytes.size(), tmp);
  } catch (const Error& e) {
    ::close(fd);
    throw Error(std::string("checkpoint: ") + e.what());
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fileError("fsync", tmp);
  }
  if (::close(fd) != 0) fileError("close", tmp);
  if (!previous.empty() && fs::exists(path)) {
    if (::rename(path.c_str(), previous.c_str()) != 0) fileError("rename to " + previous.string(), path);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) fileError("rename to " + path.string(), tmp);
  fsyncDirectory(path.parent_path());
}

Checkpoint readCheckpointFile(const fs::path& path, const std::string& expectedVersion) {
  // Only a regular file (a symbolic link to one) of at most kMaxCheckpointBytes is read: not
  // a directory, and not a device or FIFO, which would block or never end. O_NONBLOCK: opening
  // a FIFO does not wait for a writer; the type is checked on what was opened.
  const std::string name = "checkpoint " + path.string();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw ConfigError(name + " cannot be read: " + std::strerror(errno));
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ConfigError(name + " cannot be read: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISDIR(st.st_mode) ? "a directory" : S_ISCHR(st.st_mode) ? "a character device"
                       : S_ISBLK(st.st_mode) ? "a block device" : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISSOCK(st.st_mode) ? "a socket" : "not a file";
    throw ConfigError(name + " is not a regular file (" + kind + ")");
  }
  if (std::uint64_t(st.st_size) > kMaxCheckpointBytes)
    throw ConfigError(name + " is " + std::to_string(st.st_size) + " bytes, more than the " +
                      std::to_string(kMaxCheckpointBytes) + " a checkpoint may have: it is not one");
  std::string bytes(std::size_t(st.st_size), '\0');
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ConfigError(name + " cannot be read: " + std::strerror(errno));
    if (n == 0) break;  // shorter now than fstat said: decoded as it is (truncated)
    got += std::size_t(n);
  }
  bytes.resize(got);
  return decodeCheckpoint(bytes, expectedVersion, path.string());
}

}  // namespace grainpile::protocol
