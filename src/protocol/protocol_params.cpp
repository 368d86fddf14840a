// The parameters of the tilt protocol and its observers, checked with their keys, and the
// integrator a protocol stage runs (declared in tilt_protocol.hpp).
#include "grainpile/protocol/tilt_protocol.hpp"

#include <cmath>
#include <sstream>

#include "grainpile/core/error.hpp"

namespace grainpile::protocol {

std::unique_ptr<integrate::Integrator> makeIntegrator(const IntegratorParams& params) {
  requireParam(std::isfinite(params.restartInterval) && params.restartInterval >= 0 && params.restartInterval <= 1e4,
               "integrator.restart_interval", params.restartInterval, "in [0, 10000] s (0: no restart inside a stage)");
  if (params.kind == IntegratorKind::Verlet)
    return std::make_unique<integrate::VerletIntegrator>(params.verlet);
  return std::make_unique<integrate::ArkodeIntegrator>(params.arkode);
}

void ObserveParams::validate() const {
  requireParam(std::isfinite(sampleInterval) && sampleInterval > 0, "observe.sample_interval",
               sampleInterval, "> 0 s");
  requireParam(std::isfinite(pathResolution) && pathResolution >= 0 &&
                   (pathResolution == 0 || pathResolution <= sampleInterval),
               "observe.path_resolution", pathResolution, "in [0, observe.sample_interval] s");
  requireParam(std::isfinite(roughnessWindow) && roughnessWindow > 0, "observe.roughness_window",
               roughnessWindow, "> 0 s");
  requireParam(roughnessSnapshots >= 2 && roughnessSnapshots <= 1000, "observe.roughness_snapshots",
               roughnessSnapshots, "in [2, 1000]");
  requireParam(std::isfinite(filterTime) && filterTime > 0, "observe.filter_time", filterTime, "> 0 s");
  requireParam(std::isfinite(onsetDistance) && onsetDistance > 0, "observe.onset_distance",
               onsetDistance, "> 0 (diameters)");
  requireParam(std::isfinite(onsetQuantile) && onsetQuantile > 0 && onsetQuantile < 1,
               "observe.onset_quantile", onsetQuantile, "in (0, 1)");
  requireParam(std::isfinite(trajectoryInterval) && trajectoryInterval > 0, "observe.trajectory_interval",
               trajectoryInterval, "> 0 s");
  requireParam(std::isfinite(commencementSpeed) && commencementSpeed > 0 && commencementSpeed <= 1000,
               "observe.commencement_speed", commencementSpeed, "in (0, 1000] m/s");
  requireParam(std::isfinite(minimumRule.skipTime) && minimumRule.skipTime >= 0 && minimumRule.skipTime <= 1e4,
               "observe.minimum_skip_time", minimumRule.skipTime, "in [0, 10000] s");
  requireParam(std::isfinite(minimumRule.breathingWindow) && minimumRule.breathingWindow > 0 &&
                   minimumRule.breathingWindow <= 1e4,
               "observe.minimum_breathing_window", minimumRule.breathingWindow, "in (0, 10000] s");
  requireParam(std::isfinite(minimumRule.prominenceFactor) && minimumRule.prominenceFactor >= 1 &&
                   minimumRule.prominenceFactor <= 1e6,
               "observe.minimum_prominence_factor", minimumRule.prominenceFactor, "in [1, 1e6]");
  requireParam(minimumRule.minBreathingMinima >= 1 && minimumRule.minBreathingMinima <= 1000,
               "observe.minimum_breathing_count", double(minimumRule.minBreathingMinima), "in [1, 1000]");
}

void ProtocolParams::validate() const {
  requireParam(std::isfinite(tiltStartDeg) && tiltStartDeg >= 0 && tiltStartDeg < 89,
               "protocol.tilt_start", tiltStartDeg, "in [0, 89) deg");
  requireParam(std::isfinite(tiltStepDeg) && tiltStepDeg > 0 && tiltStepDeg <= 45,
               "protocol.tilt_step", tiltStepDeg, "in (0, 45] deg");
  requireParam(std::isfinite(tiltMaxDeg) && tiltMaxDeg >= tiltStartDeg && tiltMaxDeg < 89,
               "protocol.tilt_max", tiltMaxDeg, "in [protocol.tilt_start, 89) deg");
  requireParam(std::isfinite(tiltDuration) && tiltDuration > 0, "protocol.t_max", tiltDuration, "> 0 s");
  requireParam(std::isfinite(minTiltDuration) && minTiltDuration >= 0 && minTiltDuration <= tiltDuration,
               "protocol.min_time", minTiltDuration, "in [0, protocol.t_max] s");
  requireParam(std::isfinite(arrestSpeed) && arrestSpeed >= 0, "protocol.arrest_speed", arrestSpeed,
               ">= 0 m/s");
  requireParam(std::isfinite(postOnsetTime) && postOnsetTime >= 0, "protocol.post_onset_time",
               postOnsetTime, ">= 0 s");
  requireParam(std::isfinite(checkInterval) && checkInterval > 0 && checkInterval <= tiltDuration,
               "protocol.check_interval", checkInterval, "in (0, protocol.t_max] s");
  requireParam(std::isfinite(arrestInterval) && arrestInterval > 0 && arrestInterval <= tiltDuration,
               "protocol.arrest_interval", arrestInterval, "in (0, protocol.t_max] s");
  requireParam(std::isfinite(settleTime) && settleTime >= 0, "protocol.settle_time", settleTime,
               ">= 0 s");
  requireParam(std::isfinite(quenchTime) && quenchTime >= 0, "protocol.quench_time", quenchTime,
               ">= 0 s (0: no quench)");
  requireParam(std::isfinite(checkpointInterval) && checkpointInterval >= 0, "checkpoint.interval",
               checkpointInterval, ">= 0 s (0: checkpoints at stage ends only)");
  if (checkpointInterval > 0) {
    const double ratio = checkpointInterval / checkInterval;
    const double whole = std::round(ratio);
    if (!(whole >= 1 && whole < 1e15 && std::abs(ratio - whole) <= 1e-9 * whole)) {
      std::ostringstream out;
      out.precision(10);
      out << "checkpoint.interval must be 0 or a whole multiple of protocol.check_interval = "
          << checkInterval << " s (got " << checkpointInterval << " s)";
      throw ConfigError(out.str());
    }
  }
}

}  // namespace grainpile::protocol
