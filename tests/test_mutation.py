"""Random mutations of valid robot files load into a Robot or raise ModelError, nothing else.

Mutations: delete a key, replace a value by a random string / number / list / None / bool,
duplicate a line (a duplicated key, or a YAML error), change a unit, truncate the text.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pkm_ked.errors import ModelError
from pkm_ked.model.robot import Robot
from pkm_ked.topology import load_robot
from pkm_ked.topology.yaml_io import read

ROBOTS = Path(__file__).parent.parent / "robots"
TEXTS = [(ROBOTS / "sprint_z3.yaml").read_text(), (ROBOTS / "polishing_5dof.yaml").read_text()]
#: the files as plain data: tree mutations are dumped as JSON (a subset of YAML 1.2), which
#: is much faster to write and read than round-trip YAML
DATA = [read(t).data for t in TEXTS]
UNITS = ["mm", "m", "deg", "rad", "N/um", "N*m/rad", "MN*m/rad", "kg", "g/cm^3", "GPa", "Pa",
         "m/s^2", "kg*m^2", "s", "furlong", "", "N", "1/m", "m^-2", "µm"]


def _nodes(node, out):
    """Every (container, key) of the tree."""
    if isinstance(node, dict):
        for k in list(node):
            out.append((node, k))
            _nodes(node[k], out)
    elif isinstance(node, list):
        for i in range(len(node)):
            out.append((node, i))
            _nodes(node[i], out)
    return out


values = st.one_of(
    st.text(max_size=12), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
    st.lists(st.one_of(st.integers(-5, 5), st.text(max_size=4)), max_size=4),
    st.none(), st.booleans(),
    st.sampled_from(["1 mm", "-3 N/um", "20 MN*m/rad", "x", "-z", "P", "S", "composite_S",
                     "fixed", "U", "inf", "1e400", "{}", "[]"]),
)


def _mutate_tree(data, pick, action, value):
    tree = copy.deepcopy(data)
    nodes = _nodes(tree, [])
    container, key = nodes[pick % len(nodes)]
    if action == "delete":
        del container[key]
    else:
        container[key] = value
    return json.dumps(tree, indent=1)


def _mutate_text(text, pick, action, unit):
    lines = text.splitlines(keepends=True)
    if action == "duplicate":
        k = pick % len(lines)
        lines.insert(k, lines[k])
        return "".join(lines)
    if action == "truncate":
        return text[: pick % len(text)]
    matches = list(re.finditer(r"(?<=\d )[A-Za-zµ][A-Za-zµ*/^\-0-9]*", text))
    m = matches[pick % len(matches)]
    return text[: m.start()] + unit + text[m.end():]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.integers(0, 1), pick=st.integers(0, 10**6),
       action=st.sampled_from(["delete", "replace", "duplicate", "unit", "truncate"]),
       value=values, unit=st.sampled_from(UNITS))
def test_mutation_gives_robot_or_model_error(which, pick, action, value, unit):
    text = TEXTS[which]
    if action in ("delete", "replace"):
        mutated = _mutate_tree(DATA[which], pick, action, value)
    else:
        mutated = _mutate_text(text, pick, action, unit)
    try:
        robot = load_robot(mutated)
    except ModelError as err:
        assert err.issues and str(err)
        for issue in err.issues:
            assert issue.message
    else:
        assert isinstance(robot, Robot)


# ---------------------------------------------------------------- the same mutations through the CLI

_CLI_RUNNER = None


def _cli(args):
    global _CLI_RUNNER
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    if _CLI_RUNNER is None:
        _CLI_RUNNER = CliRunner()
    return _CLI_RUNNER.invoke(app, args)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.integers(0, 1), pick=st.integers(0, 10**6),
       action=st.sampled_from(["delete", "replace", "duplicate", "unit", "truncate"]),
       value=values, unit=st.sampled_from(UNITS))
def test_cli_on_mutated_files_exits_0_or_2(which, pick, action, value, unit):
    """``pkm-ked check`` and ``pkm-ked solve`` on a mutated file: exit 0 (a valid robot) or 2
    (a user error with its message), never 3 (an internal error) nor a traceback."""
    import tempfile

    text = TEXTS[which]
    if action in ("delete", "replace"):
        mutated = _mutate_tree(DATA[which], pick, action, value)
    else:
        mutated = _mutate_text(text, pick, action, unit)
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "mutated.yaml"
        f.write_text(mutated, encoding="utf-8")
        for args in (["check", str(f)], ["solve", str(f)]):
            r = _cli(args)
            assert r.exit_code in (0, 2), (args[0], r.exit_code, r.output[-2000:])
            assert "Traceback" not in r.output and "internal error" not in r.output, r.output[-2000:]
            if r.exit_code == 2:
                assert r.output.startswith("error:") or "\nerror:" in r.output or "error:" in r.output
