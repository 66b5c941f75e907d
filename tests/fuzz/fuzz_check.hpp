#pragma once
/// What every fuzz target of a `dyntraj` subcommand checks, whatever the subcommand: the program's
/// contract for any bytes (an exception with a message and nothing written, or one line of JSON)
/// and helpers for the finiteness of what it wrote.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>

namespace dyntraj_fuzz {

[[noreturn]] inline void fail(std::string_view what, std::string_view input,
                              std::string_view output) {
  std::fprintf(stderr, "fuzz: %.*s\n  input:  %.*s\n  output: %.*s\n",
               static_cast<int>(what.size()), what.data(), static_cast<int>(input.size()),
               input.data(), static_cast<int>(std::min<std::size_t>(output.size(), 2000)),
               output.data());
  std::abort();
}

/// A path to the first value in `value` (recursively) that is null or a non-finite number, or
/// empty when there is none (nlohmann dumps NaN and infinity as null).
inline std::string first_non_finite(const nlohmann::json& value, const std::string& path) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      return path + " is null";
    case nlohmann::json::value_t::number_float:
      return std::isfinite(value.get<double>()) ? "" : path + " is not finite";
    case nlohmann::json::value_t::array:
      for (std::size_t i = 0; i < value.size(); ++i)
        if (auto bad = first_non_finite(value[i], path + "[" + std::to_string(i) + "]");
            !bad.empty())
          return bad;
      return "";
    case nlohmann::json::value_t::object:
      for (const auto& [key, member] : value.items())
        if (auto bad = first_non_finite(member, path + "." + key); !bad.empty()) return bad;
      return "";
    default:
      return "";
  }
}

/// Runs `command(input, out)` and checks the program's contract. Returns the parsed answer
/// (an object with status "ok", or "suboptimal": `solve`'s word for an allocation whose optimiser
/// gave up, a trajectory within the limits all the same), or null when the input was refused.
/// `accept_error(message)` may turn a refusal into a failure (strict modes).
template <class Command, class AcceptError>
nlohmann::json run_command(std::string_view input, Command&& command, AcceptError&& accept_error) {
  std::ostringstream out;
  int status = -1;
  try {
    status = command(input, out);
  } catch (const std::bad_alloc&) {
    fail("std::bad_alloc: an allocation blow-up, not an input error", input, out.str());
  } catch (const std::exception& e) {
    if (std::string_view(e.what()).empty()) fail("exception with an empty message", input, "");
    if (!out.str().empty()) fail("output written before the exception", input, out.str());
    if (!accept_error(std::string_view(e.what())))
      fail(std::string("strict: ") + e.what(), input, "");
    return nullptr;
  }
  const std::string text = out.str();
  if (status != 0) fail("non-zero status without an exception", input, text);
  if (text.empty() || text.back() != '\n' || text.find('\n') != text.size() - 1)
    fail("the answer is not exactly one line", input, text);
  nlohmann::json answer;
  try {
    answer = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("the answer is not valid JSON: ") + e.what(), input, text);
  }
  const std::string verdict = answer.is_object() ? answer.value("status", "") : "";
  if (verdict != "ok" && verdict != "suboptimal")
    fail("the answer is not an object with status \"ok\" or \"suboptimal\"", input, text);
  return answer;
}

/// True when DYNTRAJ_FUZZ_STRICT=1 is set (see the targets for what it tightens).
inline bool strict() {
  static const bool value = [] {
    const char* flag = std::getenv("DYNTRAJ_FUZZ_STRICT");
    return flag != nullptr && std::string_view(flag) == "1";
  }();
  return value;
}

}  // namespace dyntraj_fuzz
