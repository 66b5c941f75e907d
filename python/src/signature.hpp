#pragma once
/// Python's own argument binding for every function and method of the module: each takes
/// (*args, **kwargs) and binds them to its declared parameters, raising the TypeErrors Python
/// raises for a function written in Python ("solve() got an unexpected keyword argument 'foo'");
/// its docstring opens with its typed signature, spelt as in python/dyntraj/_dyntraj.pyi.

#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dyntraj::python {

namespace py = pybind11;

/// One parameter: its name, its type as the stubs write it, and its default (null: required).
struct Param {
  std::string name;
  std::string type;
  py::object default_value;
};

class Arguments;

/// A function's parameters as Python sees them. Built in steps:
/// Signature("Trajectory", "sample", "Samples").arg("times", "ArrayLike").keyword_only()
///     .arg("out", "Optional[Samples]", py::none())
class Signature {
 public:
  /// `owner`: the class of a method ("" for a module function); `name` "__init__" is its
  /// constructor, which messages call `owner()`.
  Signature(std::string owner, std::string name, std::string returns);

  /// A parameter; without a default it is required. Positional-or-keyword until keyword_only().
  Signature& arg(std::string name, std::string type, py::object default_value = {});
  /// The parameters declared after this are keyword-only (a `*` in the signature).
  Signature& keyword_only();
  /// Other keywords are accepted when named here (shown as `**name: Any`); any other one raises.
  Signature& options(std::string name, std::vector<std::string> accepted);

  /// Binds a call's arguments as Python binds them to a `def` with these parameters; raises
  /// TypeError with Python's words for too many positionals, an unknown or repeated keyword, or a
  /// missing argument. An unknown keyword's message lists the accepted ones.
  [[nodiscard]] Arguments bind(const py::args& args, const py::kwargs& kwargs) const;

  /// "name(self, a: float, *, b: int = 3) -> R", then a blank line and `text`.
  [[nodiscard]] std::string doc(std::string_view text) const;

  /// How messages name the function: "solve", "Trajectory.evaluate", "Waypoint".
  [[nodiscard]] std::string call_name() const;
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] const std::vector<Param>& params() const noexcept { return params_; }
  /// TypeError "f() got an unexpected keyword argument 'key' (accepted: ...)".
  [[noreturn]] void unexpected_keyword(std::string_view key) const;

 private:
  std::string owner_, name_, returns_;
  std::vector<Param> params_;
  std::size_t keyword_only_from_ = static_cast<std::size_t>(-1);
  std::string options_name_;
  std::vector<std::string> accepted_options_;
};

/// One call's arguments, by parameter name: the value given, else the default.
class Arguments {
 public:
  /// The argument for `name` (a declared parameter: std::logic_error otherwise).
  [[nodiscard]] py::handle operator[](std::string_view name) const;
  /// Whether the caller gave `name` (rather than leaving its default).
  [[nodiscard]] bool given(std::string_view name) const;
  /// The keywords collected by Signature::options, each an accepted name.
  [[nodiscard]] const py::dict& options() const noexcept { return options_; }

 private:
  friend class Signature;
  explicit Arguments(const Signature& signature) : signature_(&signature) {}
  [[nodiscard]] std::size_t index(std::string_view name) const;
  const Signature* signature_;
  std::vector<py::object> values_;  ///< per parameter; null where not given
  py::dict options_;
};

/// Defines module function `signature.name()`: `f(const Arguments&)`.
template <class F>
void def_function(py::module_& m, Signature signature, std::string_view text, F f) {
  auto s = std::make_shared<const Signature>(std::move(signature));
  const std::string name = s->name(), doc = s->doc(text);
  m.def(
      name.c_str(),
      [s, f](const py::args& args, const py::kwargs& kwargs) { return f(s->bind(args, kwargs)); },
      doc.c_str());
}

/// Defines method `signature.name()` of `cls`: `f(Self&, const Arguments&)`.
template <class Self, class Class, class F>
void def_method(Class& cls, Signature signature, std::string_view text, F f) {
  auto s = std::make_shared<const Signature>(std::move(signature));
  const std::string name = s->name(), doc = s->doc(text);
  cls.def(
      name.c_str(),
      [s, f](Self& self, const py::args& args, const py::kwargs& kwargs) {
        return f(self, s->bind(args, kwargs));
      },
      doc.c_str());
}

/// def_method for a method of one parameter called once per sample (evaluate, preview): a call
/// that binds goes straight to `f(Self&, py::handle)` through pybind11's own binding, any other to
/// the Signature, which raises Python's TypeError for it. The docstring is the Signature's.
template <class Self, class Class, class F>
void def_sample_method(Class& cls, Signature signature, std::string_view text, F f) {
  auto s = std::make_shared<const Signature>(std::move(signature));
  const std::string name = s->name(), doc = s->doc(text), param = s->params().at(0).name;
  cls.def(
      name.c_str(), [f](Self& self, py::handle x) { return f(self, x); }, py::arg(param.c_str()),
      doc.c_str());
  cls.def(name.c_str(), [s, f, param](Self& self, const py::args& args, const py::kwargs& kwargs) {
    return f(self, s->bind(args, kwargs)[param]);
  });
}

/// Defines the constructor of `cls`: `f(const Arguments&)` returns the new value (or a holder).
template <class Class, class F>
void def_init(Class& cls, Signature signature, std::string_view text, F f) {
  auto s = std::make_shared<const Signature>(std::move(signature));
  const std::string doc = s->doc(text);
  cls.def(py::init([s, f](const py::args& args, const py::kwargs& kwargs) {
            return f(s->bind(args, kwargs));
          }),
          doc.c_str());
}

}  // namespace dyntraj::python
