#include "json_input.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <set>

#include "dyntraj/error.hpp"
#include "dyntraj/input_domain.hpp"

namespace dyntraj::cli {

namespace {

std::string join_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

/// "a string", "an array", ... for "must be X, got <kind>" messages.
std::string kind_of(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_float:
      return "a floating-point number";
    default:
      return "a number";
  }
}

std::string read_all(std::string_view source) {
  if (source == "-") {
    std::string text((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
    if (std::cin.bad()) throw InvalidInput("input: cannot read standard input");
    return text;
  }
  const std::filesystem::path path(source);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InvalidInput("input: " + std::string(source) + " is a directory, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput("input: cannot open " + std::string(source));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InvalidInput("input: cannot read " + std::string(source));
  return text;
}

/// Tracks where the parser is, so a duplicate key can be named by its full path. nlohmann's
/// callback parser reports object/array starts and ends, keys and primitive values in order.
/// Paths are built only when reporting, so memory stays linear in the nesting depth.
class DuplicateKeyGuard {
 public:
  /// Deeper than this is no waypoint file; refusing it bounds the work on hostile input.
  static constexpr std::size_t kMaxDepth = 512;

  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (frames_.size() >= kMaxDepth)
          throw InvalidInput("input is nested more than " + std::to_string(kMaxDepth) +
                             " levels deep");
        frames_.push_back({event == Json::parse_event_t::object_start, {}, 0, {}});
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        frames_.pop_back();
        count_element();
        break;
      case Json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second)
          throw InvalidInput("duplicate key " + Json(path()).dump());
        break;
      }
      case Json::parse_event_t::value:
        count_element();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool is_object;
    std::string key;    // current key (objects)
    std::size_t index;  // index of the current element (arrays)
    std::set<std::string> keys;
  };
  void count_element() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }
  /// Path of the current key, e.g. "waypoints[1].position".
  [[nodiscard]] std::string path() const {
    std::string p;
    for (const Frame& f : frames_)
      p = f.is_object ? join_path(p, f.key) : p + "[" + std::to_string(f.index) + "]";
    return p;
  }
  std::vector<Frame> frames_;
};

}  // namespace

std::optional<std::string_view> input_argument(std::span<const std::string_view> args,
                                               std::string_view usage, std::string_view help,
                                               std::ostream& out) {
  if (args.size() > 1) throw InvalidInput(std::string(usage) + " (too many arguments)");
  const std::string_view source = args.empty() ? "-" : args[0];
  if (source == "--help" || source == "-h") {
    out << usage << "\n  " << help << '\n';
    return std::nullopt;
  }
  if (source.size() > 1 && source.starts_with('-'))
    throw InvalidInput(std::string(usage) + " (unknown option " + std::string(source) + ")");
  return source;
}

Json read_json_input(std::string_view source) { return parse_json_text(read_all(source)); }

Json parse_json_text(std::string_view text) {
  try {
    return Json::parse(text, DuplicateKeyGuard{});
  } catch (const Json::exception& e) {
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix; keep its line and column.
    std::string_view what = e.what();
    if (const auto end = what.find("] "); what.starts_with("[json.exception") && end != what.npos)
      what.remove_prefix(end + 2);
    throw InvalidInput("input is not valid JSON: " + std::string(what));
  }
}

std::string describe(const Json& value) {
  constexpr std::size_t kMaxLength = 40;
  std::string text = value.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (text.size() > kMaxLength) text = text.substr(0, kMaxLength - 3) + "...";
  return text;
}

void JsonField::fail(std::string_view what) const {
  throw InvalidInput(name() + " " + std::string(what));
}

void JsonField::expect_object(std::initializer_list<std::string_view> allowed) const {
  if (!value_->is_object()) fail("must be an object, got " + kind_of(*value_));
  for (const auto& [key, member] : value_->items()) {
    bool known = false;
    for (std::string_view name : allowed) known = known || key == name;
    if (known) continue;
    std::string list;
    for (std::string_view name : allowed) list += (list.empty() ? "" : ", ") + std::string(name);
    throw InvalidInput("unknown key " + Json(join_path(path_, key)).dump() + " (allowed: " + list +
                       ")");
  }
}

std::optional<JsonField> JsonField::find(std::string_view key) const {
  const auto it = value_->find(key);
  if (it == value_->end()) return std::nullopt;
  return JsonField(*it, join_path(path_, key));
}

JsonField JsonField::at(std::string_view key) const {
  if (auto member = find(key)) return *member;
  throw InvalidInput(join_path(path_, key) + " is required");
}

std::size_t JsonField::array_size() const {
  if (!value_->is_array()) fail("must be an array, got " + kind_of(*value_));
  return value_->size();
}

JsonField JsonField::element(std::size_t i) const {
  return JsonField((*value_)[i], path_ + "[" + std::to_string(i) + "]");
}

double JsonField::number() const {
  if (!value_->is_number()) fail("must be a number, got " + kind_of(*value_));
  const double x = value_->get<double>();
  // The parser refuses overflow, but keep the promise for any other source of values.
  if (!std::isfinite(x)) fail("must be finite");
  return x;
}

double JsonField::positive_number() const {
  const double x = number();
  if (!(x > 0.0)) fail("must be > 0, got " + describe(*value_));
  return x;
}

std::int64_t JsonField::integer() const {
  if (!value_->is_number_integer()) fail("must be an integer, got " + kind_of(*value_));
  if (value_->is_number_unsigned() &&
      value_->get<std::uint64_t>() >
          static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    fail("is too large, got " + describe(*value_));
  return value_->get<std::int64_t>();
}

std::string JsonField::string() const {
  if (!value_->is_string()) fail("must be a string, got " + kind_of(*value_));
  return value_->get<std::string>();
}

Eigen::Vector3d JsonField::vector3() const {
  if (!value_->is_array() || value_->size() != 3)
    fail("must be an array of 3 numbers, got " +
         (value_->is_array() ? "an array of " + std::to_string(value_->size()) : kind_of(*value_)));
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = element(k).number();
  return v;
}

std::array<std::optional<double>, 3> JsonField::optional_vector3() const {
  if (!value_->is_array() || value_->size() != 3)
    fail("must be an array of 3 numbers or nulls, got " +
         (value_->is_array() ? "an array of " + std::to_string(value_->size()) : kind_of(*value_)));
  std::array<std::optional<double>, 3> v;
  for (int k = 0; k < 3; ++k) {
    const JsonField e = element(k);
    if (e.value().is_null()) continue;
    const double x = e.number();
    if (!(std::abs(x) <= kMaxMagnitude))
      e.fail("must be within [-1e6, 1e6] (or null: unbounded), got " + format_bound(x));
    v[k] = x;
  }
  return v;
}

std::vector<double> JsonField::numbers() const {
  const std::size_t n = array_size();
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = element(i).number();
  return x;
}

std::string format_bound(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

}  // namespace dyntraj::cli
