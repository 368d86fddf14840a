#pragma once
/**
 * The `fit` subcommand: estimates the exponent tau of D(s) from displacement samples, by
 * the paper's form, a log-log slope and the Clauset-Shalizi-Newman maximum likelihood
 * (grainpile::analysis), and prints one row per method or a JSON document.
 *
 * Input is a CSV file (a header row, s in the column named by --column, default "s", else
 * "s_m"; or one number per line without header: fit::readSampleTable) or a run directory
 * holding displacements.csv (tilt_deg,time_s,grain,s_m) and optionally summary.json, which
 * gives the bin width (binWidthFromSummary). The rules for choosing rows, bin width and
 * ranges are printed by `grainpile fit --help`.
 *
 * The callback throws grainpile::ConfigError for every input problem (missing or empty
 * file, a non-numeric or negative cell with its line number, too few samples); main maps it
 * to exit code 2.
 */
#include <CLI/CLI.hpp>

/// Registers the `fit` subcommand on app.
void addFitCommand(CLI::App& app);
