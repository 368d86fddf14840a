#pragma once
/**
 * Checkpoint files: a ProtocolState (tilt_protocol.hpp) with what an application needs to
 * continue its outputs, in a versioned binary file with a checksum.
 *
 * Layout (format 4; older formats are refused: format 1 had no cadence counters and no
 * integrator memory, format 2 no roughness rows and no prominent minima, format 3 no
 * quench); integers are
 * little-endian, a double is the u64 of its IEEE-754 bits (so every value round-trips
 * exactly):
 *   bytes 0-7     magic "GPCHKPT\n"
 *   bytes 8-11    u32 format (kCheckpointFormat)
 *   bytes 12-19   u64 payload length P
 *   bytes 20..    payload, P bytes
 *   last 4 bytes  u32 CRC-32 (IEEE 802.3 polynomial, the value of zlib's crc32) of bytes
 *                 0 .. 19 + P
 * Payload, in this order; a string or vector is a u64 count followed by its elements:
 *   string  program version (refused if it is not the reader's)
 *   string  configuration (JSON text, opaque here)
 *   u64     FNV-1a 64 of the configuration text
 *   u64     FNV-1a 64 of the pile (pileHash)
 *   u64 count, then per output file: string name, u64 size in bytes at the checkpoint
 *   the ProtocolState: u64 stage, u64 completed tilts, u64 check times, u64 arrest times,
 *     u64 checkpoint positions, u64 restart positions (passed in the stage), State, f64
 *     energy budget, f64 pending quench time, the integrator's memory (u64 vector integers, f64 vector reals;
 *     Integrator::save, empty for ARKODE and at stage ends), the TiltProgress (State start, u64 vectors surface and top layers, u64 rule,
 *     f64 tEnd, displacement progress: u64 next index, f64 vectors lastX, lastY, path;
 *     roughness progress: u64 next index, u64 stored, f64 vector ring, u64 row count then
 *     per row f64 time, W, w; TiltResult), and the
 *     RunResult (SettleResult, vector of TiltResult, u64 avalanche, f64 tilt, f64 time,
 *     stats, f64 wall seconds)
 *   State = u64 grains, u64 aux, f64 time, f64 vector values (4 grains + aux of them);
 *   stats = u64 steps, u64 force evaluations, u64 rejected steps.
 * Nothing may follow the last field.
 */
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "grainpile/model/pile.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

namespace grainpile::protocol {

inline constexpr std::uint32_t kCheckpointFormat = 4;

/// Size of an output file when the checkpoint was written.
struct OutputFileSize {
  std::string name;
  std::uint64_t bytes = 0;
};

struct Checkpoint {
  std::string version;             ///< program version that wrote it
  std::string config;              ///< the resolved configuration (JSON text)
  std::uint64_t configHash = 0;    ///< fnv1a64 of config
  std::uint64_t pileHash = 0;      ///< pileHash of the run's pile
  std::vector<OutputFileSize> outputs;
  ProtocolState protocol;
};

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), equal to zlib's crc32(0, data, n).
std::uint32_t crc32(const void* data, std::size_t size);
/// FNV-1a 64-bit hash.
std::uint64_t fnv1a64(const void* data, std::size_t size);
/// FNV-1a 64 over the pile's box width, radii, masses, layers and initial state (bits).
std::uint64_t pileHash(const model::Pile& pile);

/// The file's bytes (layout above).
std::string encodeCheckpoint(const Checkpoint& checkpoint);

/**
 * Parses and checks a checkpoint.
 * @param name the file's name, for messages
 * @param expectedVersion the reader's program version
 * @throws ConfigError naming the file: not a checkpoint, another format, truncated, checksum
 *   mismatch ("corrupted"), another program version, a configuration hash mismatch, or a
 *   malformed payload
 */
Checkpoint decodeCheckpoint(std::string_view bytes, const std::string& expectedVersion,
                            const std::string& name);

/**
 * Writes path atomically: the bytes go to path + ".tmp", which is fsync'ed; an existing
 * path is renamed to previous (when previous is not empty); the temporary file is renamed to
 * path; the directory is fsync'ed (writes checked through core/output_file.hpp). A crash at
 * any point leaves path complete, or, between the two renames, previous and path + ".tmp"
 * (`run --resume` takes the newest valid one of the three).
 * @throws Error if a file operation fails
 */
void writeCheckpointFile(const std::filesystem::path& path, const Checkpoint& checkpoint,
                         const std::filesystem::path& previous = {});

/// The largest checkpoint file readCheckpointFile reads: 4 GiB, a stated cap. Within the size
/// budget (apps/config_schema.cpp, runBudget: at most 1e5 grains) a checkpoint is at most about
/// 1.1 GB: 8 bytes x 1000 roughness snapshots x 1e5 top-layer grains for the Eq. 6-7 ring, 24
/// bytes x at most 1e7 roughness rows of the tilt (0.24 GB), plus
/// some 100 bytes per grain (docs/checkpoints.md).
inline constexpr std::uint64_t kMaxCheckpointBytes = std::uint64_t(4) << 30;

/**
 * Reads and decodes path, which must be a regular file (or a symbolic link to one) of at most
 * kMaxCheckpointBytes.
 * @throws ConfigError naming the file as decodeCheckpoint, or if it cannot be opened, is not
 *   a regular file (a directory, a device, a FIFO) or is larger than kMaxCheckpointBytes
 */
Checkpoint readCheckpointFile(const std::filesystem::path& path, const std::string& expectedVersion);

}  // namespace grainpile::protocol
