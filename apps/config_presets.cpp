#include "config_presets.hpp"

#include <string>

namespace grainpile::app {

// The paper-* presets: the paper's pile (layers 300/298/300/298 in the paper's box of 300
// sigma) and protocol. The disordered ones use the preparation that the preparation map on
// that box (validation/onset_study.py, validation/results/onset/onset_study.md) found closest
// to the paper's angles, with the ARKODE table and tolerance that reproduce the Verlet
// statistics there at the fewest force evaluations (the onset study's tolerance study,
// docs/performance.md "Which integrator the presets use"); the -lattice ones
// are the paper read literally (the touching lattice, Verlet at the paper's step), which
// slides at about 30 degrees.
namespace {

/// The paper's pile, disordered by a size spread (the map's preparation), the map's protocol
/// and ARKODE with the model's table and tolerance (the tolerance study): the [pile], [protocol] and
/// [integrator] tables of the disordered paper-* presets. modelTable: their [model] table.
std::string disorderedPaperPile(const std::string& comment, const std::string& modelTable, const std::string& spread,
                                const std::string& table, const std::string& rtol) {
  return comment + modelTable + "settling_drag_rate = 100.0\n[pile]\nsize_spread = " + spread + R"(
spacing_factor = 1.02
displacement_amplitude = 1.5e-5
max_initial_overlap = 0.05
[protocol]
tilt_start = 7.0
tilt_max = 35.0
[integrator]
method = "arkode"
table = ")" + table + "\"\nrtol = " + rtol + "\n";
}

}  // namespace

const std::map<std::string, std::string>& presets() {
  static const std::map<std::string, std::string> table = {
      {"paper-A", disorderedPaperPile(R"(
# Model A, eta 0.95, the paper's pile with radii uniform in r (1 +- 0.03): the preparation
# of the map closest to the paper's 17 degrees (validation/results/onset/onset_study.md).
# ARKODE BOGACKI_SHAMPINE_4_2_3 at rtol 1e-5: of the configurations that gave model A the
# Verlet statistics there, the one with the fewest force evaluations (the tolerance study).
)", "[model]\ntype = \"A\"\neta = 0.95\n", "0.03", "BOGACKI_SHAMPINE_4_2_3", "1e-5")},
      {"paper-A-eta0.5", disorderedPaperPile(R"(
# Model A with eta 0.5 on paper-A's preparation (radii uniform in r (1 +- 0.03)), and
# paper-A's integrator (the tolerance study ran model A at eta 0.95).
)", "[model]\ntype = \"A\"\neta = 0.5\n", "0.03", "BOGACKI_SHAMPINE_4_2_3", "1e-5")},
      {"paper-B", disorderedPaperPile(R"(
# Model B, e = 0.75, the paper's pile with radii uniform in r (1 +- 0.05): the preparation
# of the map closest to the paper's 18 degrees (validation/results/onset/onset_study.md).
# ARKODE DORMAND_PRINCE_7_4_5 at rtol 1e-5: of the configurations that gave model B the
# Verlet statistics there, the one with the fewest force evaluations (the tolerance study).
)", "[model]\ntype = \"B\"\nrestitution = 0.75\n", "0.05", "DORMAND_PRINCE_7_4_5", "1e-5")},
      {"paper-C", disorderedPaperPile(R"(
# Model C: model B's pile and normal law (e = 0.75, radii uniform in r (1 +- 0.05)) with
# Coulomb friction mu = 0.3 at every contact and rotation (docs/physics.md "Model C"). mu 0.3
# is a choice, of the order of glass on glass; the friction study (validation/README.md)
# runs mu 0 to 0.5. ARKODE DORMAND_PRINCE_7_4_5 at rtol 1e-5, as paper-B.
)", "[model]\ntype = \"C\"\nrestitution = 0.75\nfriction = 0.3\n", "0.05", "DORMAND_PRINCE_7_4_5", "1e-5")},
      {"paper-A-lattice", R"(
# Model A, eta 0.95, the paper read literally: the touching lattice of equal disks, Verlet
# at the paper's dt = 1e-7 s. Slides at about 30 degrees, not the paper's 17.
[model]
type = "A"
eta = 0.95
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"paper-B-lattice", R"(
# Model B, e = 0.75, the paper read literally: the touching lattice of equal disks, Verlet
# at the paper's dt = 1e-7 s. Slides at about 30 degrees, not the paper's 18.
[model]
type = "B"
restitution = 0.75
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"quick", R"(
# A small model A pile (4 layers of 40/39 grains in a 40-sigma box) disordered as paper-A
# (radii uniform in r (1 +- 0.03)): surface motion below the avalanche, a slide in seconds.
[model]
type = "A"
eta = 0.95
settling_drag_rate = 100.0
[pile]
layers = [40, 39, 40, 39]
size_spread = 0.03
spacing_factor = 1.02
displacement_amplitude = 1.5e-5
[protocol]
settle_time = 0.3
tilt_start = 10.0
tilt_step = 2.0
tilt_max = 40.0
t_max = 0.25
post_onset_time = 0.05
[integrator]
method = "verlet"
dt = 2e-6
)"},
  };
  return table;
}

}  // namespace grainpile::app
