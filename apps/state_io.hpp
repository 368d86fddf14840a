#pragma once
// Reading and writing pile states: a restartable CSV, and extended XYZ for OVITO.
#include <filesystem>
#include <istream>
#include <string>

#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::app {

/**
 * CSV state: a first line "# grainpile state box_width_m=<L> time_s=<t>", a header
 * "x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg", one row per grain. Written through a temporary
 * file and renamed (writeFileAtomically), so it is never half-written.
 * @throws Error naming the file when it cannot be written
 */
void writeStateCsv(const std::filesystem::path& path, const State& state, const model::System& system);

/**
 * Reads a CSV state into a Pile.
 * @throws ConfigError with the line number for a malformed box width, a wrong header, a
 *   wrong column count, a non-number, a radius outside [0.5, 2] grain.radius, a mass <= 0, a
 *   grain outside the box (centre outside 0 <= x <= L, y >= 0), or grains overlapping each
 *   other, a wall or the base row beyond maxOverlap; and for fewer than 3 grains
 */
model::Pile readStateCsv(const std::filesystem::path& path, const GrainParams& grain, double maxOverlap);
/// As above, from a stream; name stands for the file in messages.
model::Pile readStateCsv(std::istream& in, const std::string& name, const GrainParams& grain, double maxOverlap);

/// Extended XYZ (OVITO): species, pos (z = 0), velo, radius; tilt and time in the comment.
void writeExtendedXyz(const std::filesystem::path& path, const State& state, const model::System& system,
                      double tiltDeg);

}  // namespace grainpile::app
