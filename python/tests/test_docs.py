"""docs/python.md agrees with the module, and its examples run.

What the page documents is checked against what the module says of itself, not against a list
copied here: each signature of the API table against the function's own (inspect.signature of a
Python function, the typed first docstring line of a compiled one), each `.attribute` against the
class it is named after (the row's class or return type, or the class last named in the same
paragraph), the race options and their defaults against race_config(), the keys of a race's row
against race(), and the accepted keywords against the list the module's TypeError for an unknown
keyword gives.

Every ```python block of docs/python.md and README.md runs as a script in a scratch folder (Agg
backend, a timeout) unless FRAGMENTS lists it by its first line with the reason it cannot; those
are compiled only and reported as skipped. A block neither run nor listed cannot exist: a block is
run unless listed, and a listed block that is not on the page fails the test.
"""
import ast
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dyntraj

ROOT = Path(__file__).resolve().parents[2]
PAGES = ["docs/python.md", "README.md"]
PROBE = "zz_probe"
TIMEOUT = 60  # [s] per block

# Blocks that are not complete programs, by (page, first line), and why.
FRAGMENTS = {
    ("docs/python.md", "# dask scheduler and dask worker running on the machines"):
        "needs a Dask cluster at tcp://scheduler-host:8786 (test_race.py runs a sweep on a "
        "LocalCluster instead)",
}

FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
SPAN = re.compile(r"`([^`]+)`")
CLASSES = {name: getattr(dyntraj, name) for name in dyntraj.__all__
           if inspect.isclass(getattr(dyntraj, name)) and not issubclass(getattr(dyntraj, name), Exception)}
REQUIRED = object()  # the default of a parameter without one


def page(name):
    return (ROOT / name).read_text(encoding="utf-8")


def code_blocks():
    """(page, first line, language, body) of every fenced block of PAGES."""
    found = []
    for name in PAGES:
        for match in FENCE.finditer(page(name)):
            lines = [line for line in match.group(2).splitlines() if line.strip()]
            found.append((name, lines[0].strip() if lines else "", match.group(1), match.group(2)))
    return found


def prose(name):
    """The page without its fenced blocks, as units: each table row (a list of cells) or paragraph
    (a list of one text), with the section heading it is under."""
    text = FENCE.sub("", page(name))
    units, heading, paragraph = [], "", []
    for line in text.splitlines() + [""]:
        if line.startswith("#"):
            heading = line.strip("# ").strip()
        if line.startswith("|"):
            cells = [c.strip() for c in re.split(r"\|(?=(?:[^`]*`[^`]*`)*[^`]*$)", line.strip())[1:-1]]
            if not all(re.fullmatch(r":?-+:?", c) for c in cells):
                units.append((heading, cells))
            continue
        if line.strip() and not line.startswith("#"):
            paragraph.append(line.strip())
        elif paragraph:
            units.append((heading, [" ".join(paragraph)]))
            paragraph = []
    return units


def table(name, header):
    """The rows (lists of cells) of the table of `name` whose header row is `header`."""
    rows, inside = [], False
    for _, cells in prose(name):
        if len(cells) > 1 and cells == header:
            inside = True
        elif inside and len(cells) == len(header):
            rows.append(cells)
        elif inside:
            break
    assert rows, f"{name}: no table with the header {header}"
    return rows


def parse_def(text):
    """The ast.FunctionDef of a signature written `name(params)` or `name(params) -> R`."""
    return ast.parse(f"def {text}: ...").body[0]


def parameters_of_def(fn):
    """[(kind, name, default)] of an ast.FunctionDef, without self; default REQUIRED or a value."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [REQUIRED] * (len(positional) - len(a.defaults)) + [ast.literal_eval(d) for d in a.defaults]
    for arg, default in zip(positional, defaults):
        out.append(("positional", arg.arg, default))
    if a.vararg:
        out.append(("*args", a.vararg.arg, REQUIRED))
    for arg, default in zip(a.kwonlyargs, a.kw_defaults):
        out.append(("keyword", arg.arg, REQUIRED if default is None else ast.literal_eval(default)))
    if a.kwarg:
        out.append(("**kwargs", a.kwarg.arg, REQUIRED))
    return [p for p in out if p[1] != "self"]


KINDS = {inspect.Parameter.POSITIONAL_OR_KEYWORD: "positional",
         inspect.Parameter.POSITIONAL_ONLY: "positional", inspect.Parameter.VAR_POSITIONAL: "*args",
         inspect.Parameter.KEYWORD_ONLY: "keyword", inspect.Parameter.VAR_KEYWORD: "**kwargs"}


def parameters_of(obj):
    """[(kind, name, default)] of what the module says of a function, method or class."""
    if inspect.isclass(obj):
        obj = obj.__init__
    if inspect.isfunction(obj):  # written in Python
        return [(KINDS[p.kind], p.name, REQUIRED if p.default is p.empty else p.default)
                for p in inspect.signature(obj).parameters.values()]
    first = (obj.__doc__ or "").split("\n", 1)[0]
    return parameters_of_def(parse_def(first))


def check_signature(where, documented, actual):
    """The parameters written in the docs against the module's: names, kinds and defaults."""
    assert [(k, n) for k, n, _ in documented] == [(k, n) for k, n, _ in actual], \
        f"{where}: parameters {documented} != the module's {actual}"
    for (kind, name, doc_default), (_, _, default) in zip(documented, actual):
        if kind in ("*args", "**kwargs"):
            continue
        assert (doc_default is REQUIRED) == (default is REQUIRED), f"{where}: {name} required or not"
        if default is not REQUIRED:
            assert doc_default == default and type(doc_default) is type(default), \
                f"{where}: {name}={doc_default!r} documented, the default is {default!r}"


def accepted_keywords(call):
    """The keywords `call` accepts, from its TypeError for an unknown one."""
    with pytest.raises(TypeError) as info:
        call(**{PROBE: 1})
    message = str(info.value)
    assert f"got an unexpected keyword argument '{PROBE}'" in message, message
    return re.search(r"\(accepted: ([^)]*)\)", message).group(1).split(", ")


def api_rows():
    return [row for row in table("docs/python.md", ["name", "what"])]


def test_every_public_name_has_a_row_of_the_api_table():
    # Result classes, which only the module makes, may be named anywhere on the page instead.
    made_by_the_module = {"AllocationResult", "ModificationResult"}
    rows = {re.match(r"`(\w+)", row[0]).group(1) for row in api_rows()}
    spans = set(SPAN.findall(FENCE.sub("", page("docs/python.md"))))
    missing = {name for name in set(dyntraj.__all__) - {"__version__"} - rows
               if not (name in made_by_the_module and name in spans)}
    assert not missing, f"not in the API table of docs/python.md: {sorted(missing)}"


def test_every_documented_signature_and_default_is_the_modules():
    checked = 0
    for first, _ in api_rows():
        signature = SPAN.match(first).group(1)
        if "(" not in signature:
            assert hasattr(dyntraj, signature), signature
            continue
        fn = parse_def(signature)
        assert hasattr(dyntraj, fn.name), f"docs/python.md documents {fn.name}, which is not in dyntraj"
        check_signature(signature, parameters_of_def(fn), parameters_of(getattr(dyntraj, fn.name)))
        checked += 1
    assert checked >= 10, checked


def owner_of_row(first):
    """The class whose attributes a row of the API table names: the one it constructs or returns."""
    spans = SPAN.findall(first)
    name = re.match(r"\w+", spans[0]).group(0)
    if name in CLASSES:
        return CLASSES[name]
    returned = spans[1] if len(spans) > 1 else ""
    return CLASSES.get(returned)


def documented_attributes():
    """[(unit text, class, span)] for every `.name` or `.name(params)` span of docs/python.md."""
    out = []
    for _, cells in prose("docs/python.md"):
        owner = owner_of_row(cells[0]) if len(cells) == 2 and cells[0].startswith("`") else None
        for text in cells[1:] if len(cells) == 2 else cells:
            for span in SPAN.findall(text):
                if span in CLASSES:
                    owner = CLASSES[span]
                elif re.match(r"\.\w", span):
                    out.append((text[:60], owner, span[1:]))
    return out


def test_every_documented_attribute_exists_where_it_is_documented():
    found = documented_attributes()
    assert len(found) > 60, len(found)
    for where, owner, span in found:
        assert owner is not None, f"docs/python.md: `.{span}` follows no class name ({where}...)"
        name = re.match(r"\w+", span).group(0)
        assert hasattr(owner, name), f"docs/python.md: {owner.__name__} has no attribute {name!r} ({where}...)"
        if "(" in span and not span.endswith("()"):
            documented = parameters_of_def(parse_def(span))
            actual = parameters_of(getattr(owner, name))
            names = [n for _, n, _ in actual]
            assert [n for _, n, _ in documented] == [n for n in names if n in {d for _, d, _ in documented}], \
                f"{owner.__name__}.{span}: parameters not the method's {names}"
            for _, param, default in documented:
                if default is not REQUIRED:
                    assert default == dict((n, d) for _, n, d in actual)[param], f"{owner.__name__}.{span}"


def test_every_attribute_of_every_class_is_documented():
    documented = {(owner, re.match(r"\w+", span).group(0)) for _, owner, span in documented_attributes()}
    for cls in CLASSES.values():
        constructor = {n for _, n, _ in parameters_of(cls)} if cls in (dyntraj.Waypoint, dyntraj.State) else set()
        public = {name for name in dir(cls) if not name.startswith("_")}
        missing = {name for name in public if (cls, name) not in documented and name not in constructor}
        assert not missing, f"docs/python.md does not name {cls.__name__}.{sorted(missing)}"


def test_the_race_options_and_their_defaults_are_the_modules():
    rows = table("docs/python.md", ["option", "default", "meaning"])
    documented = {SPAN.match(option).group(1): ast.literal_eval(SPAN.match(default).group(1))
                  for option, default, _ in rows}
    accepted = accepted_keywords(dyntraj.race)
    assert accepted == accepted_keywords(dyntraj.race_config) and accepted[0] == "scenario"
    assert sorted(documented) == sorted(accepted[1:]), "race options: docs/python.md vs the module"
    config = dyntraj.race_config()
    assert sorted(config) == sorted(documented)
    for option, default in documented.items():
        assert config[option] == default and type(config[option]) is type(default), \
            f"race option {option}: documented default {default!r}, race_config() has {config[option]!r}"
    assert "scenario" in inspect.signature(dyntraj.race).parameters


def test_the_keys_of_a_race_row_are_the_modules_in_order():
    keys = [key for cells in table("docs/python.md", ["keys", "what"]) for key in SPAN.findall(cells[0])]
    assert keys == list(dyntraj.race(laps=1))


def test_the_dynamic_trajectory_keywords_are_the_modules():
    documented = [SPAN.match(cells[0]).group(1) for cells in table("docs/python.md", ["keyword", "C++ field"])]
    explicit = [n for _, n, _ in parameters_of(dyntraj.DynamicTrajectory) if n != "options"]
    assert sorted(documented + explicit) == sorted(accepted_keywords(dyntraj.DynamicTrajectory))


def test_every_function_refuses_an_unknown_keyword_listing_the_accepted_ones():
    for name in dyntraj.__all__:
        obj = getattr(dyntraj, name)
        if callable(obj) and not (inspect.isclass(obj) and issubclass(obj, Exception)) and \
                obj not in (dyntraj.AllocationResult, dyntraj.ModificationResult):
            accepted = accepted_keywords(obj)
            assert accepted and all(a.isidentifier() for a in accepted), (name, accepted)


# ---- the examples ----

BLOCKS = [b for b in code_blocks() if b[2] == "python"]


def test_every_listed_fragment_is_on_a_page():
    keys = {(name, first) for name, first, _, _ in BLOCKS}
    stale = set(FRAGMENTS) - keys
    assert not stale, f"FRAGMENTS names blocks that are not on the pages: {stale}"


@pytest.mark.parametrize("block", BLOCKS, ids=[f"{b[0]}:{b[1][:40]}" for b in BLOCKS])
def test_python_block_runs(block, tmp_path):
    name, first, _, body = block
    compile(body, f"{name}: {first}", "exec")  # fragments too: at least valid Python
    if (name, first) in FRAGMENTS:
        pytest.skip(f"fragment: {FRAGMENTS[(name, first)]}")
    script = tmp_path / "block.py"
    script.write_text(body, encoding="utf-8")
    # The dyntraj these tests import, whatever the folder the block runs in.
    package = str(Path(dyntraj.__file__).resolve().parents[1])
    path = os.pathsep.join([package] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=path)
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=TIMEOUT)
    assert p.returncode == 0, f"{name}: the block starting {first!r} failed:\n{p.stderr[-3000:]}"
