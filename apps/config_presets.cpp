#include "config_presets.hpp"

namespace grainpile::app {

const std::map<std::string, std::string>& presets() {
  static const std::map<std::string, std::string> table = {
      {"paper-A", R"(
[model]
type = "A"
eta = 0.95
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"paper-A-eta0.5", R"(
[model]
type = "A"
eta = 0.5
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"paper-B", R"(
[model]
type = "B"
restitution = 0.75
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"quick", R"(
[model]
type = "A"
eta = 0.95
settling_drag_rate = 100.0
[pile]
layers = [40, 39, 40, 39]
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
