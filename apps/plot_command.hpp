#pragma once
/**
 * The `plot` subcommand: draws the paper's figures (Figs. 1-3) as PNG files from a run
 * directory by running the Python script validation/plot_run.py (matplotlib, Agg backend).
 *
 * The script is GRAINPILE_PLOT_SCRIPT if set, else the first plot_run.py of scriptCandidates()
 * (plot_script.hpp: share/grainpile/ of an installed prefix, then the source tree); `grainpile
 * plot --help` names the one it would use.
 * The interpreter is GRAINPILE_PYTHON if set, else the first of `python3` on PATH and
 * /usr/bin/python3 that can import matplotlib. The path of this grainpile binary is handed to
 * the script, which calls `grainpile fit` for every tau it draws.
 *
 * Exit codes: the script's own; 2 (with "error: ...") when the run directory, the script or a
 * python3 with matplotlib is missing.
 */
#include <CLI/CLI.hpp>

/// Registers the `plot` subcommand on app.
void addPlotCommand(CLI::App& app);
