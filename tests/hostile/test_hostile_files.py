"""The hostile corpus (hostile_corpus.py): every file is refused by ``pkm-ked check`` (and a
subset by ``solve``) with exit code 2 and a message naming the file and the line, never exit
3 ("internal error") and never a traceback, within a bound that only a hang would exceed.
The harmless variants (BOMs, line endings, megabytes of comments) load to the same robot.
Also the library's bare-length warning."""

from __future__ import annotations

import re
import signal
import warnings
from contextlib import contextmanager
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hostile_corpus import BASE, CASES, VARIANTS
from pkm_ked.cli import app
from pkm_ked.errors import ModelError, PkmKedWarning
from pkm_ked.topology import load_robot

runner = CliRunner()
#: a hang detector, not a timing assertion: any case takes well under a second when healthy
HANG_BOUND_S = 60


@contextmanager
def hang_bound(seconds: int = HANG_BOUND_S):
    def fire(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s: a hang")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def check_refused(r, f: Path, line, words):
    out = r.output
    assert r.exit_code == 2, f"exit {r.exit_code}: {out[:2000]}"
    assert "internal error" not in out and "Traceback" not in out, out[:2000]
    m = re.search(re.escape(f.name) + r":(\d+)", out)
    assert m, f"no file:line in {out[:1000]}"
    if line is not None:
        assert int(m.group(1)) == line, out[:1000]
    for w in words:
        assert w in out, (w, out[:1000])


@pytest.mark.parametrize("name,data,line,words", CASES, ids=[c[0] for c in CASES])
def test_check_refuses(tmp_path, name, data, line, words):
    f = tmp_path / f"{name}.yaml"
    f.write_bytes(data)
    with hang_bound():
        r = runner.invoke(app, ["check", str(f)])
    check_refused(r, f, line, words)


SOLVE_SUBSET = ["alias_bomb_9x9", "huge_file_9MB", "utf16_le_bom", "e_1e300", "gravity_huge", "tab_before_a_key",
                "mass_nan", "stiffness_1e300", "python_tag", "megabytes_of_comments_then_fault"]


@pytest.mark.parametrize("name", SOLVE_SUBSET)
def test_solve_refuses(tmp_path, name):
    _, data, line, words = next(c for c in CASES if c[0] == name)
    f = tmp_path / f"{name}.yaml"
    f.write_bytes(data)
    with hang_bound():
        r = runner.invoke(app, ["solve", str(f), "--json", str(tmp_path / "r.json")])
    check_refused(r, f, line, words)
    assert not (tmp_path / "r.json").exists()


def _fingerprint(robot):
    """The robot's description (file line dropped) and its home deflection under gravity."""
    import numpy as np

    from pkm_ked.diagnostics.describe import describe_robot
    from pkm_ked.solvers.static import solve_static

    text = "\n".join(l for l in describe_robot(robot).splitlines() if not l.startswith("file:"))
    return text, np.asarray(solve_static(robot, robot.pose()).platform_displacement).tolist()


@pytest.mark.parametrize("name,data", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_harmless_variants_load_the_same_robot(tmp_path, name, data):
    f = tmp_path / f"{name}.yaml"
    f.write_bytes(data)
    base = tmp_path / "base.yaml"
    base.write_text(BASE, encoding="utf-8")
    with hang_bound():
        r, r0 = load_robot(f), load_robot(base)
    assert _fingerprint(r) == _fingerprint(r0)


def test_anchor_and_alias_of_the_polishing_robot_still_load():
    """A normal anchor/alias (robots/polishing_5dof.yaml) is not an alias bomb."""
    robot = load_robot(Path(__file__).resolve().parents[2] / "robots" / "polishing_5dof.yaml")
    assert robot.name


def test_bare_length_over_20_m_warns_with_the_value(tmp_path):
    f = tmp_path / "mm_as_m.yaml"
    f.write_text(BASE.replace("origin: {xyz: [0, 0, 550 mm]}", "origin: {xyz: [0, 0, 550]}", 1))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            load_robot(f)
        except ModelError:  # whether 550 m limbs still close is not the point here
            pass
    msgs = [str(w.message) for w in caught if issubclass(w.category, PkmKedWarning)]
    assert any("550 is read as 550 m" in m for m in msgs), msgs
    r = runner.invoke(app, ["check", str(f)])
    assert "warning: 550 is read as 550 m" in r.output


def test_bare_length_below_the_bound_does_not_warn(tmp_path):
    f = tmp_path / "ok.yaml"
    f.write_text(BASE.replace("origin: {xyz: [0, 0, 550 mm]}", "origin: {xyz: [0, 0, 0.55]}", 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error", PkmKedWarning)
        load_robot(f)


def test_corpus_size():
    assert len(CASES) >= 60
