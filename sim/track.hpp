#pragma once
/// The race track: gates (some moving, any orientation), laps, and the gate-passing geometry.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dyntraj::race {

/// How a moving gate's centre travels along its axis.
enum class GateProfile {
  triangle,  ///< constant speed between ±amplitude (the built-in stadium's gates)
  sine,      ///< amplitude·sin(2π·phase + (speed/amplitude)·t): peak speed `speed`
};

/// A square gate opening in the plane through its centre with normal `normal`, the direction it
/// must be flown through (any unit vector). The opening's axes are `lateral()` (horizontal unless
/// the gate faces straight up or down) and `up()`, with lateral × up = normal.
struct Gate {
  Eigen::Vector3d nominal_centre = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();         ///< unit
  double opening = 1.5;                                      ///< side of the square opening [m]
  bool dynamic = false;                                      ///< moves along `axis` when true
  std::optional<Eigen::Vector3d> axis;  ///< unit direction of motion; empty = lateral()
  GateProfile profile = GateProfile::triangle;
  double amplitude = 1.0;     ///< the centre stays within ±amplitude of nominal [m]
  double speed = 0.1;         ///< triangle: constant speed; sine: peak speed [m/s]
  double phase = 0.0;         ///< triangle: [s] time offset into the wave; sine: [turns]
  bool random_phase = false;  ///< the race draws `phase` from its seed instead

  /// Unit, in the opening's plane: e3 × normal normalised, or e1 × normal when the gate faces
  /// (nearly) straight up or down.
  [[nodiscard]] Eigen::Vector3d lateral() const;
  /// Unit, in the opening's plane: normal × lateral() (e3 for an upright gate).
  [[nodiscard]] Eigen::Vector3d up() const;
  /// Offset of the centre along the axis at time t [m], within ±amplitude.
  [[nodiscard]] double offset(double t) const;
  [[nodiscard]] Eigen::Vector3d centre(double t) const {
    return nominal_centre + offset(t) * axis.value_or(lateral());
  }
};

/// Result of checking one step of the vehicle's motion against one gate.
enum class Crossing {
  none,  ///< the step did not cross the gate's plane forwards near the gate
  pass,  ///< crossed with the whole body (sphere of the vehicle radius) inside the opening
  miss,  ///< crossed the plane near the gate but not (entirely) inside the opening
};

struct CrossingResult {
  Crossing crossing = Crossing::none;
  double fraction = 0.0;  ///< where on the step the plane was crossed, 0..1
  double lateral = 0.0;   ///< offset of the crossing point from the centre along lateral() [m]
  double vertical = 0.0;  ///< … along up() [m]
};

/// Whether the straight step from `from` to `to` crosses the plane through `centre` with normal
/// `gate.normal` forwards (signed distance from < 0 to ≥ 0) and where. A crossing point whose
/// in-plane distance from the centre is at most `near_radius` is a pass when
/// |lateral| ≤ opening/2 − body_radius and |vertical| ≤ opening/2 − body_radius (the body fits,
/// edges included), a miss otherwise; farther away it is ignored (another part of the track).
[[nodiscard]] CrossingResult check_crossing(const Gate& gate, const Eigen::Vector3d& centre,
                                            const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                            double body_radius, double near_radius = 4.0);
/// The same for a moving gate: its centre is `centre_from` when the step starts and `centre_to`
/// when it ends, each signed distance taken at its own time (so a gate sliding along its normal
/// cannot slip past a step boundary), the crossing point against the centre of that instant.
[[nodiscard]] CrossingResult check_crossing(const Gate& gate, const Eigen::Vector3d& centre_from,
                                            const Eigen::Vector3d& centre_to,
                                            const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                            double body_radius, double near_radius = 4.0);

/// The race: gates flown in order, `laps` times, then a finish point to stop at.
struct Track {
  std::vector<Gate> gates;  ///< one lap, in flight order
  int laps = 3;
  std::string name = "stadium";                      ///< the scenario's name, for outputs
  Eigen::Vector3d start = Eigen::Vector3d::Zero();   ///< the vehicle hovers here at t = 0 [m]
  Eigen::Vector3d finish = Eigen::Vector3d::Zero();  ///< where the last lap ends, at rest [m]

  [[nodiscard]] int gate_instances() const { return laps * static_cast<int>(gates.size()); }
  /// Gate of instance k (waypoint id k): gates[k mod size].
  [[nodiscard]] const Gate& gate_of(int instance) const {
    return gates[static_cast<std::size_t>(instance) % gates.size()];
  }
  /// Nominal length of one lap through the gates' nominal centres [m].
  [[nodiscard]] double lap_length() const;
};

/// The benchmark's track: 8 gates on a ~96 m lap (two 16 m straights joined by turns of ~7 m
/// radius, heights 1.5–3.5 m), gates 0, 2, 4, 6 dynamic with a phase drawn from `seed`.
[[nodiscard]] Track make_stadium_track(std::uint64_t seed, int laps = 3);

}  // namespace dyntraj::race
