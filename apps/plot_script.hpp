#pragma once
/**
 * Where `grainpile plot` and `grainpile ensemble --plot` find their Python scripts
 * (plot_run.py, plot_ensemble.py), looked for in this order:
 *   1. <directory of this binary>/GRAINPILE_INSTALL_SCRIPT_DIR: an installed binary, bin/
 *      beside share/grainpile/ in its prefix (found through /proc/self/exe, so a prefix copied
 *      or moved elsewhere still finds its own scripts);
 *   2. the binary's own directory (a script copied beside the binary);
 *   3. GRAINPILE_SCRIPT_SOURCE_DIR, the source tree's validation/ (a binary in its build tree).
 * The directories are set at configure time; a build that leaves one undefined skips it.
 */
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace grainpile::app {

/// The places looked at for the script `name`, in order (see the header comment).
std::vector<std::filesystem::path> scriptCandidates(const std::string& name);

/// The first of scriptCandidates(name) that is a regular file, or none.
std::optional<std::filesystem::path> findScript(const std::string& name);

/// The candidates as one comma-separated list, for messages.
std::string candidateList(const std::vector<std::filesystem::path>& candidates);

}  // namespace grainpile::app
