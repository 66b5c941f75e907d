#pragma once
/// Race scenario files (`dyntraj race --scenario FILE`): a track, a vehicle, limits, perception and
/// computation in one strict JSON document, every key documented in docs/cli.md.

#include <string_view>

#include "json_input.hpp"
#include "race.hpp"

namespace dyntraj::cli {

/// Applies the scenario document to `config`: every key given replaces the configuration's value,
/// every key absent keeps it (the race defaults). Throws InvalidInput naming the field for an
/// unknown key, a wrong type or a value out of range; `config` is then unchanged. A non-unit
/// `normal` or `axis` is normalised; a zero one is refused.
void apply_scenario(const Json& document, race::RaceConfig& config);

/// Reads FILE and applies it (apply_scenario); the file's name is in every message.
void load_scenario(std::string_view path, race::RaceConfig& config);

}  // namespace dyntraj::cli
