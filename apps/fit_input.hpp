#pragma once
/**
 * The input of `grainpile fit`: the displacement samples of a CSV file (read through
 * CsvTable) and the rows selected from them by tilt and sample time.
 */
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fit_options.hpp"

namespace grainpile::app::fit {

/// The columns of a displacement table that the fit needs.
struct SampleTable {
  std::string path;
  std::string column;             ///< name of the s column, "" when headerless
  std::vector<double> s;          ///< [m]
  std::vector<double> tilt;       ///< [deg], empty when the file has no tilt_deg
  std::vector<double> time;       ///< [s], empty when the file has no time_s
  std::vector<std::size_t> line;  ///< line number of each row
};

/**
 * Reads s (from requestedColumn; "" means "s", else "s_m"), and tilt_deg and time_s when the
 * header has them. A file whose first line is one number is read as one number per line.
 * @throws ConfigError naming the file and line: a missing column, a short row, a cell that
 *   is not a finite number, s < 0; and for a file without samples
 */
SampleTable readSampleTable(const std::string& path, const std::string& requestedColumn);

struct Selection {
  std::vector<double> samples;  ///< selected, before the --min-s cut [m]
  nlohmann::json description = nullptr;  ///< what was selected, for JSON
  std::string text;             ///< the same, for the table
};

/**
 * The rows of one tilt (args.tilt, within 1e-6 relative; default the largest) and, within
 * it, one sample time (the nearest to args.time; default the last). Nothing is pooled.
 * @throws ConfigError when --tilt or --time names a column the table lacks, or a tilt it
 *   does not hold
 */
Selection selectRows(const SampleTable& table, const FitArguments& args);

}  // namespace grainpile::app::fit
