#include "signature.hpp"

#include <algorithm>
#include <stdexcept>

namespace dyntraj::python {

namespace {

/// "'a'", "'a' and 'b'", "'a', 'b', and 'c'" (Python's list of missing arguments).
std::string quoted_list(const std::vector<std::string>& names) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) text += names.size() == 2 ? " and " : i + 1 == names.size() ? ", and " : ", ";
    text += "'" + names[i] + "'";
  }
  return text;
}

}  // namespace

Signature::Signature(std::string owner, std::string name, std::string returns)
    : owner_(std::move(owner)), name_(std::move(name)), returns_(std::move(returns)) {}

Signature& Signature::arg(std::string name, std::string type, py::object default_value) {
  params_.push_back({std::move(name), std::move(type), std::move(default_value)});
  return *this;
}

Signature& Signature::keyword_only() {
  keyword_only_from_ = params_.size();
  return *this;
}

Signature& Signature::options(std::string name, std::vector<std::string> accepted) {
  options_name_ = std::move(name);
  accepted_options_ = std::move(accepted);
  return *this;
}

std::string Signature::call_name() const {
  if (owner_.empty()) return name_;
  return name_ == "__init__" ? owner_ : owner_ + "." + name_;
}

void Signature::unexpected_keyword(std::string_view key) const {
  std::string accepted;
  for (const Param& p : params_) accepted += (accepted.empty() ? "" : ", ") + p.name;
  for (const std::string& name : accepted_options_)
    accepted += (accepted.empty() ? "" : ", ") + name;
  throw py::type_error(call_name() + "() got an unexpected keyword argument '" + std::string(key) +
                       "'" + (accepted.empty() ? "" : " (accepted: " + accepted + ")"));
}

Arguments Signature::bind(const py::args& args, const py::kwargs& kwargs) const {
  // CPython's order: positionals into their slots, then each keyword (unknown, or a slot already
  // filled), then the count of positionals, then what is missing.
  Arguments a(*this);
  a.values_.resize(params_.size());
  const std::size_t positional = std::min(keyword_only_from_, params_.size());
  for (std::size_t i = 0; i < std::min(args.size(), positional); ++i) a.values_[i] = args[i];
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    const auto p = std::find_if(params_.begin(), params_.end(),
                                [&](const Param& param) { return param.name == name; });
    if (p != params_.end()) {
      py::object& slot = a.values_[static_cast<std::size_t>(p - params_.begin())];
      if (slot)
        throw py::type_error(call_name() + "() got multiple values for argument '" + name + "'");
      slot = py::reinterpret_borrow<py::object>(value);
    } else if (std::find(accepted_options_.begin(), accepted_options_.end(), name) !=
               accepted_options_.end()) {
      a.options_[key] = value;
    } else {
      unexpected_keyword(name);
    }
  }
  if (args.size() > positional) {
    std::size_t required = 0;
    for (std::size_t i = 0; i < positional; ++i) required += params_[i].default_value ? 0 : 1;
    const std::string takes = required == positional ? std::to_string(positional)
                                                     : "from " + std::to_string(required) + " to " +
                                                           std::to_string(positional);
    // Python's plural: "from 0 to 1 positional arguments", "1 positional argument".
    throw py::type_error(call_name() + "() takes " + takes + " positional argument" +
                         (positional == 1 && required == 1 ? "" : "s") + " but " +
                         std::to_string(args.size()) + (args.size() == 1 ? " was" : " were") +
                         " given");
  }
  for (const bool keyword : {false, true}) {
    std::vector<std::string> missing;
    for (std::size_t i = keyword ? positional : 0; i < (keyword ? params_.size() : positional); ++i)
      if (!a.values_[i] && !params_[i].default_value) missing.push_back(params_[i].name);
    if (!missing.empty())
      throw py::type_error(call_name() + "() missing " + std::to_string(missing.size()) +
                           " required " + (keyword ? "keyword-only" : "positional") + " argument" +
                           (missing.size() == 1 ? "" : "s") + ": " + quoted_list(missing));
  }
  return a;
}

std::string Signature::doc(std::string_view text) const {
  std::string sig = name_ + "(";
  bool first = true;
  const auto item = [&](const std::string& s) {
    sig += (first ? "" : ", ") + s;
    first = false;
  };
  if (!owner_.empty()) item("self");
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (i == keyword_only_from_) item("*");
    const Param& p = params_[i];
    item(p.name + ": " + p.type +
         (p.default_value ? " = " + py::repr(p.default_value).cast<std::string>() : ""));
  }
  if (!options_name_.empty()) item("**" + options_name_ + ": Any");
  sig += ") -> " + returns_;
  return text.empty() ? sig : sig + "\n\n" + std::string(text);
}

std::size_t Arguments::index(std::string_view name) const {
  const std::vector<Param>& params = signature_->params();
  for (std::size_t i = 0; i < params.size(); ++i)
    if (params[i].name == name) return i;
  throw std::logic_error(signature_->call_name() + ": no parameter " + std::string(name));
}

py::handle Arguments::operator[](std::string_view name) const {
  const std::size_t i = index(name);
  return values_[i] ? py::handle(values_[i]) : py::handle(signature_->params()[i].default_value);
}

bool Arguments::given(std::string_view name) const {
  return static_cast<bool>(values_[index(name)]);
}

}  // namespace dyntraj::python
