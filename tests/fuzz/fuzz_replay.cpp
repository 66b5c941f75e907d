/// libFuzzer target for the `dyntraj replay` input path (tools/dyntraj/replay_command.cpp), called
/// in-process on the fuzzer's bytes exactly as `dyntraj replay` calls it on a file's contents.
///
/// Property, for any bytes: an exception with a message and nothing written (exit status 2), or
/// one line holding one JSON object with status "ok", samples, events and waypoint_times, in which
/// every number is finite. The one null the contract allows is a waypoint_times entry (an id whose
/// passing time is not known); see fuzz_check.hpp for crashes, hangs and allocation limits.

#include <cstdint>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using dyntraj_fuzz::fail;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const nlohmann::json answer = dyntraj_fuzz::run_command(input, dyntraj::cli::replay_json_text,
                                                          [](std::string_view) { return true; });
  if (answer.is_null()) return 0;
  const std::string text = answer.dump();
  for (const char* key : {"samples", "events", "waypoint_times"})
    if (!answer.contains(key)) fail(std::string("the answer has no ") + key, input, text);
  if (!answer["waypoint_times"].is_object()) fail("waypoint_times is not an object", input, text);
  for (const char* key : {"samples", "events"})
    if (const std::string bad = dyntraj_fuzz::first_non_finite(answer[key], key); !bad.empty())
      fail(bad, input, text);
  for (const auto& [id, t] : answer["waypoint_times"].items())
    if (!t.is_null() && !(t.is_number() && std::isfinite(t.get<double>())))
      fail("waypoint_times." + id + " is neither a finite number nor null", input, text);
  return 0;
}
