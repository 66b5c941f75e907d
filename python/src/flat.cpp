/// flat_outputs: the attitude, thrust and body rates that fly a State (docs/flat-outputs.md).

#include <string>

#include "bindings.hpp"
#include "convert.hpp"
#include "dyntraj/flat_outputs.hpp"
#include "signature.hpp"

namespace dyntraj::python {

namespace {

/// None → the default model; else a dict with `gravity` [m/s²] and/or `rotor_drag` [1/s] (3,).
VehicleModel to_vehicle(py::handle value) {
  VehicleModel model;
  if (value.is_none()) return model;
  if (!py::isinstance<py::dict>(value))
    wrong_type("vehicle", "expected a dict(gravity=..., rotor_drag=...), got " + describe(value));
  for (const auto& [key, item] : py::reinterpret_borrow<py::dict>(value)) {
    const std::string name = py::str(key);
    if (name == "gravity")
      model.gravity = to_double(item, "vehicle.gravity");
    else if (name == "rotor_drag")
      model.rotor_drag = to_vec3(item, "vehicle.rotor_drag");
    else
      throw InvalidInput("vehicle: unknown key \"" + name + "\" (expected gravity, rotor_drag)");
  }
  return model;
}

const char* regime_name(FlatRegime regime) {
  switch (regime) {
    case FlatRegime::regular:
      return "regular";
    case FlatRegime::heading_fallback:
      return "heading_fallback";
    default:
      return "thrust_degenerate";
  }
}

py::dict flat_outputs_of(const Arguments& a) {
  if (!py::isinstance<State>(a["state"]))
    wrong_type("state", "expected a dyntraj.State, got " + describe(a["state"]));
  const FlatOutputs f = flat_outputs(a["state"].cast<const State&>(), to_vehicle(a["vehicle"]));
  py::array_t<double> attitude(4);
  double* q = attitude.mutable_data();
  q[0] = f.attitude.w();
  q[1] = f.attitude.x();
  q[2] = f.attitude.y();
  q[3] = f.attitude.z();
  py::dict d;
  d["attitude"] = attitude;
  d["collective_thrust"] = f.collective_thrust;
  d["collective_thrust_rate"] = f.collective_thrust_rate;
  d["body_rate"] = to_numpy(f.body_rate);
  d["body_angular_acceleration"] = to_numpy(f.body_angular_acceleration);
  d["regime"] = regime_name(f.regime);
  return d;
}

}  // namespace

void bind_flat_outputs(py::module_& m) {
  def_function(
      m,
      Signature("", "flat_outputs", "FlatOutputs")
          .arg("state", "State")
          .arg("vehicle", "Optional[dict[str, Any]]", py::none()),
      "The inputs that fly `state` exactly (differential flatness, docs/flat-outputs.md): dict "
      "of 'attitude' (unit quaternion w, x, y, z, body → world), 'collective_thrust' [m/s²], "
      "'collective_thrust_rate' [m/s³], 'body_rate' [rad/s] (3,), "
      "'body_angular_acceleration' [rad/s²] (3,), 'regime' ('regular' | 'heading_fallback' | "
      "'thrust_degenerate'). vehicle: None or dict(gravity=9.81, rotor_drag=(0, 0, 0)). Raises "
      "InvalidInput naming the field.",
      &flat_outputs_of);
}

}  // namespace dyntraj::python
