#pragma once
/**
 * The explicit Butcher tables of SUNDIALS' ERKStep as the ARKODE integrator uses them
 * (internal to the library): by name, with the "ARKODE_" prefix optional; only tables with
 * an embedding (an error estimate); and, for the tables whose last stage sits at c = 1
 * without being "first same as last", a repaired copy (fsalRepairedTable()).
 */
#include <cstdio>  // FILE, which the SUNDIALS headers use

#include <arkode/arkode.h>
#include <arkode/arkode_butcher.h>
#include <arkode/arkode_butcher_erk.h>

#include <string>
#include <vector>

namespace grainpile::integrate::detail {

/// name with the "ARKODE_" prefix (added if missing).
std::string withTablePrefix(const std::string& name);

/// The ERK tables of this SUNDIALS that load and carry an embedding.
std::vector<std::string> embeddedErkTables();

/// A built-in Butcher table, freed on scope exit; null if the name is unknown.
struct LoadedTable {
  explicit LoadedTable(const std::string& name)
      : table(ARKodeButcherTable_LoadERKByName(name.c_str())) {}
  explicit LoadedTable(ARKodeButcherTable owned) : table(owned) {}
  ~LoadedTable() {
    if (table != nullptr) ARKodeButcherTable_Free(table);
  }
  LoadedTable(const LoadedTable&) = delete;
  LoadedTable& operator=(const LoadedTable&) = delete;
  ARKodeButcherTable table;
};

/**
 * SUNDIALS 6.4 ERKStep reuses the last stage's f as f(t_{n+1}, y_{n+1}) ("first same as
 * last") whenever c_s = 1, without checking that the last row of A equals b (llnl/sundials
 * issue #311, fixed in later releases). For the tables with c_s = 1 that are not FSAL
 * (VERNER_8_5_6, HEUN_EULER_2_1_2, FEHLBERG_13_7_8, all ARK*_ERK, SAYFY_ABURUB_6_3_4) the
 * next step then starts from a wrong derivative and the order drops (Verner 6 -> 3). The
 * repair appends a stage with c = 1 and A row = b, weight 0 in b and d: its value is
 * y_{n+1}, so the reuse becomes correct, at the same s evaluations per step that a correct
 * ERKStep spends on the table (s - 1 stages and one f at the new solution).
 * Returns null when the table needs no repair.
 */
ARKodeButcherTable fsalRepairedTable(ARKodeButcherTable table);

}  // namespace grainpile::integrate::detail
