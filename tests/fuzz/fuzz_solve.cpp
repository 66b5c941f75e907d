/// libFuzzer target for the `dyntraj solve` input path (tools/dyntraj/solve_command.cpp), called
/// in-process on the fuzzer's bytes exactly as `dyntraj solve` calls it on a file's contents.
///
/// Property, for any bytes: either an exception derived from std::exception with a non-empty
/// message and nothing written (the program turns it into exit status 2 and one line on stderr),
/// or exit status 0 and one line holding one JSON object with status "ok", every key of the
/// contract, and every number finite (a NaN or infinity would be dumped as null, so null is
/// refused too). Crashes, hangs and allocation blow-ups are caught by libFuzzer itself (-timeout,
/// -rss_limit_mb, -malloc_limit_mb); std::bad_alloc is reported as a failure, not as an error.
///
/// With DYNTRAJ_FUZZ_STRICT=1 in the environment, the tool's last-resort refusals of a non-finite
/// solution count as failures too: they are correct answers (exit 2), but inside the input domain
/// they point at a numerical weakness of the library worth finding.

#include <cstdint>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "fuzz_check.hpp"

namespace {

/// The program allows 10 million samples; a fuzz input that cheap to write should stay cheap to
/// run, so the target allows fewer (the bound is the same code path either way).
constexpr dyntraj::cli::SolveBounds kBounds{.max_samples = 20'000};

bool accept_error(std::string_view message) {
  return !dyntraj_fuzz::strict() || !(message.starts_with("input: the solution is not finite") ||
                                      message.starts_with("coefficients["));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using dyntraj_fuzz::fail;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto solve = [](std::string_view text, std::ostream& out) {
    return dyntraj::cli::solve_json_text(text, out, kBounds);
  };
  const nlohmann::json answer = dyntraj_fuzz::run_command(input, solve, accept_error);
  if (answer.is_null()) return 0;
  const std::string text = answer.dump();
  for (const char* key : {"segment_times", "duration", "cost", "max_speed", "max_acceleration",
                          "coefficients", "samples", "solve_time_us"})
    if (!answer.contains(key)) fail(std::string("the answer has no ") + key, input, text);
  if (answer["coefficients"].size() != answer["segment_times"].size())
    fail("one coefficient block per segment time expected", input, text);
  // max_body_rate is null, by contract, where no body-rate bound exists (a_z + g ≤ 0 somewhere).
  nlohmann::json checked = answer;
  if (checked.contains("max_body_rate") && checked["max_body_rate"].is_null())
    checked.erase("max_body_rate");
  if (const std::string bad = dyntraj_fuzz::first_non_finite(checked, "answer"); !bad.empty())
    fail(bad, input, text);
  return 0;
}
