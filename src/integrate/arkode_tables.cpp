#include "arkode_tables.hpp"

#include <cmath>
#include <cstdlib>

namespace grainpile::integrate::detail {

namespace {

constexpr const char* kTablePrefix = "ARKODE_";

/// Every ERK table id of arkode_butcher_erk.h in SUNDIALS 6.4; availableTables() keeps those
/// the library loads and that carry an embedding (KNOTH_WOLKE_3_3 has none).
constexpr const char* kCandidateTables[] = {
    "ARKODE_HEUN_EULER_2_1_2",    "ARKODE_BOGACKI_SHAMPINE_4_2_3",
    "ARKODE_ARK324L2SA_ERK_4_2_3", "ARKODE_ZONNEVELD_5_3_4",
    "ARKODE_ARK436L2SA_ERK_6_3_4", "ARKODE_SAYFY_ABURUB_6_3_4",
    "ARKODE_CASH_KARP_6_4_5",      "ARKODE_FEHLBERG_6_4_5",
    "ARKODE_DORMAND_PRINCE_7_4_5", "ARKODE_ARK548L2SA_ERK_8_4_5",
    "ARKODE_VERNER_8_5_6",         "ARKODE_FEHLBERG_13_7_8",
    "ARKODE_KNOTH_WOLKE_3_3",      "ARKODE_ARK437L2SA_ERK_7_3_4",
    "ARKODE_ARK548L2SAb_ERK_8_4_5",
};

}  // namespace

std::string withTablePrefix(const std::string& name) {
  return name.rfind(kTablePrefix, 0) == 0 ? name : kTablePrefix + name;
}

std::vector<std::string> embeddedErkTables() {
  std::vector<std::string> result;
  for (const char* name : kCandidateTables) {
    LoadedTable loaded(name);
    if (loaded.table != nullptr && loaded.table->d != nullptr) result.emplace_back(name);
  }
  return result;
}

ARKodeButcherTable fsalRepairedTable(ARKodeButcherTable table) {
  const int s = table->stages;
  if (std::abs(table->c[s - 1] - 1.0) > 1e-12) return nullptr;
  bool fsal = true;
  for (int j = 0; j < s; ++j) fsal = fsal && std::abs(table->A[s - 1][j] - table->b[j]) <= 1e-14;
  if (fsal) return nullptr;
  const bool embedded = table->d != nullptr;
  ARKodeButcherTable repaired = ARKodeButcherTable_Alloc(s + 1, embedded ? SUNTRUE : SUNFALSE);
  if (repaired == nullptr) return nullptr;
  repaired->q = table->q;
  repaired->p = table->p;
  for (int i = 0; i <= s; ++i) {
    for (int j = 0; j <= s; ++j) {
      repaired->A[i][j] = (i < s && j < s) ? table->A[i][j] : (i == s && j < s ? table->b[j] : 0.0);
    }
    repaired->c[i] = i < s ? table->c[i] : 1.0;
    repaired->b[i] = i < s ? table->b[i] : 0.0;
    if (embedded) repaired->d[i] = i < s ? table->d[i] : 0.0;
  }
  return repaired;
}

}  // namespace grainpile::integrate::detail
