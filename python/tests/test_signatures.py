"""help() shows real signatures, the stubs' own, and every call binds its arguments as Python does.

Each function, constructor and method of the compiled module opens its docstring with its typed
signature; it must be the one python/dyntraj/_dyntraj.pyi declares (names, kinds, annotations,
defaults, return type), and no parameter may be typed `handle`. The Python functions of the
package must have the signatures of python/dyntraj/__init__.pyi. An unknown keyword, a missing
argument, too many positional ones or a repeated one raise TypeError in Python's own words.
"""
import ast
import inspect
import math
import os
import pydoc
import typing
from pathlib import Path

import pytest

import dyntraj
from dyntraj import _dyntraj

PACKAGE = Path(__file__).resolve().parents[1] / "dyntraj"
W = dyntraj.Waypoint
GOOD = [W(position=[0, 0, 1], velocity=[0, 0, 0]), W(position=[4, 2, 1]), W(position=[8, 0, 2])]
LIMITS = dict(velocity=5, acceleration=5)


def stub_defs(name):
    """{"solve": FunctionDef, "Trajectory.evaluate": FunctionDef, ...} of a stub file, and the
    {"Trajectory": {attribute names}} its classes declare as properties or annotations."""
    tree = ast.parse((PACKAGE / name).read_text(encoding="utf-8"))
    functions, attributes = {}, {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            functions[node.name] = node
        elif isinstance(node, ast.ClassDef):
            attributes[node.name] = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    if any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list):
                        attributes[node.name].add(item.name)
                    else:
                        functions[f"{node.name}.{item.name}"] = item
                elif isinstance(item, ast.AnnAssign):
                    attributes[node.name].add(item.target.id)
    return functions, attributes


def shape(fn):
    """A FunctionDef as comparable text: each parameter with its kind, annotation and default."""
    a = fn.args
    text = lambda node: None if node is None else ast.unparse(node)
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + a.defaults
    out = [("arg", p.arg, text(p.annotation), text(d)) for p, d in zip(positional, defaults)]
    out += [("kwonly", p.arg, text(p.annotation), text(d)) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.vararg:
        out.append(("*", a.vararg.arg, text(a.vararg.annotation), None))
    if a.kwarg:
        out.append(("**", a.kwarg.arg, text(a.kwarg.annotation), None))
    return out, text(fn.returns)


def compiled_callables():
    """(qualified name, object) of every function, constructor and method of _dyntraj."""
    out = []
    for name, obj in vars(_dyntraj).items():
        if inspect.isclass(obj) and not issubclass(obj, Exception):
            for member, value in vars(obj).items():
                # A result class has no constructor: its __init__ is pybind11's refusal.
                ours = member != "__init__" or type(value).__name__ != "wrapper_descriptor"
                if callable(value) and ours and (member == "__init__" or not member.startswith("__")):
                    out.append((f"{name}.{member}", value))
        elif callable(obj) and not inspect.isclass(obj):
            out.append((name, obj))
    return out


CALLABLES = compiled_callables()


def docstring_def(obj):
    first = (obj.__doc__ or "").split("\n", 1)[0]
    return ast.parse(f"def {first}: ...").body[0]


def test_help_types_every_parameter():
    text = pydoc.render_doc(dyntraj.allocate_times, renderer=pydoc.plaintext)
    assert "handle" not in text
    assert "allocate_times(waypoints: Sequence[Waypoint], *, velocity: float, acceleration: float," in text
    assert "-> AllocationResult" in text
    text = pydoc.render_doc(dyntraj.Trajectory, renderer=pydoc.plaintext)
    assert "evaluate(self, t: float) -> State" in text and "handle" not in text


@pytest.mark.parametrize("name, obj", CALLABLES, ids=[n for n, _ in CALLABLES])
def test_each_docstring_signature_is_the_stubs(name, obj):
    stubs, _ = stub_defs("_dyntraj.pyi")
    assert name in stubs, f"{name} is not in _dyntraj.pyi"
    assert "handle" not in (obj.__doc__ or ""), obj.__doc__
    fn = docstring_def(obj)
    assert fn.name == name.split(".")[-1]
    assert shape(fn) == shape(stubs[name]), f"{name}: help() and _dyntraj.pyi disagree"


def test_every_stub_is_in_the_module():
    stubs, attributes = stub_defs("_dyntraj.pyi")
    names = {n for n, _ in CALLABLES}
    assert set(stubs) == names, (set(stubs) ^ names)
    for cls, attrs in attributes.items():
        for attr in attrs:
            assert hasattr(getattr(_dyntraj, cls), attr), f"{cls}.{attr}"


def stub_namespace():
    namespace = {name: getattr(typing, name) for name in typing.__all__}
    namespace.update(os=os, Any=typing.Any)
    return namespace


@pytest.mark.parametrize("name", ["race", "race_config", "sweep"])
def test_the_python_functions_have_the_stubs_signatures(name):
    stub = stub_defs("__init__.pyi")[0][name]
    signature = inspect.signature(getattr(dyntraj, name))
    ns = stub_namespace()
    kinds = {"arg": inspect.Parameter.POSITIONAL_OR_KEYWORD, "kwonly": inspect.Parameter.KEYWORD_ONLY,
             "**": inspect.Parameter.VAR_KEYWORD}
    expected = shape(stub)[0]
    assert [(kinds[k], n) for k, n, _, _ in expected] == [(p.kind, p.name) for p in signature.parameters.values()]
    for (_, n, annotation, default), p in zip(expected, signature.parameters.values()):
        assert eval(annotation, ns) == p.annotation, n
        if default is not None:
            assert ast.literal_eval(default) == p.default, n
    assert eval(ast.unparse(stub.returns), ns) == signature.return_annotation


def python_twin(obj):
    """A function written in Python with the signature of a compiled one (no annotations)."""
    fn = docstring_def(obj)
    for arg in fn.args.args + fn.args.kwonlyargs + [fn.args.kwarg, fn.args.vararg]:
        if arg is not None:
            arg.annotation = None
    fn.returns = None
    namespace = {}
    exec(compile(ast.fix_missing_locations(ast.Module([fn], [])), "twin", "exec"), namespace)
    return namespace[fn.name]


def message(call, *args, **kwargs):
    with pytest.raises(TypeError) as info:
        call(*args, **kwargs)
    return str(info.value)


@pytest.mark.parametrize("function", [dyntraj.solve, dyntraj.allocate_times, dyntraj.flat_outputs,
                                      _dyntraj._run_races, _dyntraj._sweep_configs])
def test_binding_errors_are_pythons_own(function):
    twin = python_twin(function)
    cases = [((), {}), ((1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11), {}), ((GOOD,), {}), ((GOOD, GOOD), {}),
             ((GOOD,), {"waypoints": GOOD}), ((GOOD, [1.0]), {"segment_times": [1.0]}),
             ((), {"state": 1, "configs": 1, "waypoints": 1, "base": 1}),
             ((1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11), {"zz_probe": 1}),
             ((1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11), {"waypoints": 1, "configs": 1, "base": 1, "state": 1})]
    checked = 0
    for args, kwargs in cases:
        try:
            twin(*args, **kwargs)
        except TypeError as e:
            # Python's words; an unknown keyword's message then lists the accepted ones.
            assert message(function, *args, **kwargs).startswith(str(e)), (args, kwargs)
            checked += 1
    assert checked >= 3
    # Python's words, then the accepted keywords.
    expected = message(twin, zz_probe=1)
    assert message(function, zz_probe=1).startswith(expected + " (accepted: ")


@pytest.mark.parametrize("name, obj", CALLABLES, ids=[n for n, _ in CALLABLES])
def test_every_call_refuses_an_unknown_keyword(name, obj):
    owner, _, member = name.rpartition(".")
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    instances = {"Trajectory": traj, "DynamicTrajectory": dt, "Waypoint": GOOD[0], "State": dyntraj.State()}
    if member == "__init__":
        call, called = getattr(_dyntraj, owner), owner
    elif owner:
        call, called = getattr(instances[owner], member), name
    else:
        call, called = obj, name
    text = message(call, zz_probe=1)
    assert text.startswith(f"{called}() got an unexpected keyword argument 'zz_probe'"), text


def test_methods_count_arguments_as_python_does():
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    assert message(traj.evaluate) == "Trajectory.evaluate() missing 1 required positional argument: 't'"
    assert message(traj.evaluate, 1.0, 2.0) == \
        "Trajectory.evaluate() takes 1 positional argument but 2 were given"
    assert message(traj.sample, [0.0], None) == \
        "Trajectory.sample() takes 1 positional argument but 2 were given"  # out is keyword-only
    assert message(traj.evaluate, 1.0, t=1.0) == "Trajectory.evaluate() got multiple values for argument 't'"
    assert message(W) == "Waypoint() missing 1 required positional argument: 'position'"
    assert message(dyntraj.DynamicTrajectory, None, LIMITS) == \
        "DynamicTrajectory() takes from 0 to 1 positional arguments but 2 were given"
    dt = dyntraj.DynamicTrajectory(limits=LIMITS)
    assert message(dt.stats, 1) == "DynamicTrajectory.stats() takes 0 positional arguments but 1 was given"
    assert message(dyntraj.race, None, 1) == "race() takes from 0 to 1 positional arguments but 2 were given"
    assert math.isfinite(traj.evaluate(t=0.5).position[0])  # keywords bind as in Python
