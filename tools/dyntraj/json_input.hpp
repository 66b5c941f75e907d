#pragma once
/// Strict JSON input for the dyntraj subcommands: every failure is a dyntraj::InvalidInput whose
/// message starts with the path of the offending field ("waypoints[2].position[1] must be ...").

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dyntraj::cli {

using Json = nlohmann::json;

/// The FILE operand of `dyntraj NAME [FILE|-]`: "-" (standard input) when there is none. For
/// --help or -h it prints `usage` and `help` on two lines to `out` and returns nullopt; it throws
/// InvalidInput (starting with `usage`) for more than one argument or an unknown option.
[[nodiscard]] std::optional<std::string_view> input_argument(std::span<const std::string_view> args,
                                                             std::string_view usage,
                                                             std::string_view help,
                                                             std::ostream& out);

/// Reads the whole of FILE, or standard input for "-", and parses it as one JSON document.
/// Refuses malformed JSON and duplicate keys (nlohmann would silently keep the last one).
[[nodiscard]] Json read_json_input(std::string_view source);
/// Parses `text` as one JSON document, with the same checks as read_json_input (which calls it).
[[nodiscard]] Json parse_json_text(std::string_view text);

/// A JSON value together with the path it was found at, so every check can name its field.
/// The root has the empty path and is called "input" in messages.
/// Holds a reference: the document must outlive the field.
class JsonField {
 public:
  JsonField(const Json& value, std::string path) : value_(&value), path_(std::move(path)) {}

  [[nodiscard]] const Json& value() const noexcept { return *value_; }
  /// "waypoints[2].position", or "input" for the root.
  [[nodiscard]] std::string name() const { return path_.empty() ? "input" : path_; }

  /// Throws unless this is an object whose keys are all among `allowed`; the message names the
  /// first unknown key by its full path and lists the allowed ones.
  void expect_object(std::initializer_list<std::string_view> allowed) const;
  /// The member `key` of an object, or nullopt when absent (expect_object first).
  [[nodiscard]] std::optional<JsonField> find(std::string_view key) const;
  /// The member `key` of an object; throws naming it when absent.
  [[nodiscard]] JsonField at(std::string_view key) const;
  /// Throws unless this is an array; returns its size.
  [[nodiscard]] std::size_t array_size() const;
  /// Element i of an array (array_size first).
  [[nodiscard]] JsonField element(std::size_t i) const;

  /// A finite number.
  [[nodiscard]] double number() const;
  /// A finite number > 0.
  [[nodiscard]] double positive_number() const;
  /// An integer that fits in int64 (1.0 is refused: it is a float in JSON terms).
  [[nodiscard]] std::int64_t integer() const;
  [[nodiscard]] std::string string() const;
  /// An array of exactly 3 finite numbers.
  [[nodiscard]] Eigen::Vector3d vector3() const;
  /// An array of 3 entries, each a finite number within ±1e6 or null (no value): a box bound.
  [[nodiscard]] std::array<std::optional<double>, 3> optional_vector3() const;
  /// An array of finite numbers (any length, possibly empty).
  [[nodiscard]] std::vector<double> numbers() const;

  /// Throws InvalidInput("<name> <what>").
  [[noreturn]] void fail(std::string_view what) const;

 private:
  const Json* value_;
  std::string path_;
};

/// A short, single-line rendering of a JSON value for error messages (long values are cut).
[[nodiscard]] std::string describe(const Json& value);
/// A range bound as messages print it ("1e+06", "0.1": printf's %g).
[[nodiscard]] std::string format_bound(double x);

}  // namespace dyntraj::cli
