"""Fault injection: a real ``pkm-ked sweep`` killed by SIGINT, SIGTERM and SIGKILL while
computing and while writing its netCDF file, in process and with ``--workers 2``, with and
without an existing output. After each: the old output intact or the new one complete
(never a truncated, empty or half-written file under the final name), no orphan process,
nothing left in /dev/shm, exit code 130 (SIGINT) or 143 (SIGTERM).

The moments are made deterministic by the ``PKM_KED_TEST_PAUSE_*`` hook (pkm_ked.outputs):
the process pauses after its first chunk (``computing``), after creating the temporary
output (``before``) or with the content written but not renamed (``after``), and says so in
a file; the test signals it then. No sleeps decide what is being tested.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pytest

from fault_helpers import SPRINT, digest, finish, shm_leftovers, start, wait_no_tagged, wait_paused
from pkm_ked.outputs import INCOMPLETE_MARK
from pkm_ked.results.dataset import load_dataset, stacked

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL") or not Path("/proc").is_dir(),
                                reason="POSIX signals and /proc needed")

GRID = ["--grid", "theta=0:20deg:4", "--grid", "psi=0:270deg:4", "--set", "p_z=875mm"]
N_POSES = 16
EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -signal.SIGKILL}


@pytest.fixture(scope="module")
def old_output(tmp_path_factory):
    """A valid earlier sweep (another grid) to be overwritten: bytes to compare against."""
    from pkm_ked.results.dataset import save_dataset
    from pkm_ked.solvers.sweep import sweep
    from pkm_ked.topology import load_robot

    robot = load_robot(Path(SPRINT))
    ds = sweep(robot, {"theta": [0.0, 0.1]}, {"p_z": 0.875}, outputs=("displacement",))
    path = tmp_path_factory.mktemp("old") / "old.nc"
    save_dataset(ds, path)
    return path.read_bytes()


def _complete_new(path: Path) -> bool:
    ds = load_dataset(path)
    assert dict(ds.sizes)["theta"] == 4 and dict(ds.sizes)["psi"] == 4
    assert int(ds.attrs["n_ok"]) + int(ds.attrs["n_unreachable"]) + int(ds.attrs["n_singular"]) == N_POSES
    ok = ds.status.values == 0
    assert np.all(np.isfinite(stacked(ds, "displacement")[ok]))
    return True


CASES = [
    # (signal, stage, workers, existing output)
    (signal.SIGINT, "computing", None, True),
    (signal.SIGTERM, "computing", None, False),
    (signal.SIGKILL, "computing", None, True),
    (signal.SIGINT, "computing", 2, False),
    (signal.SIGTERM, "computing", 2, True),
    (signal.SIGKILL, "computing", 2, True),
    (signal.SIGINT, "after", 2, True),
    (signal.SIGTERM, "after", None, True),
    (signal.SIGKILL, "after", None, True),
    (signal.SIGKILL, "before", 2, False),
    (signal.SIGTERM, "before", None, True),
]


@pytest.mark.parametrize("sig,stage,workers,existing", CASES,
                         ids=[f"{s.name}-{st}-w{w or 1}-{'old' if e else 'new'}" for s, st, w, e in CASES])
def test_signal_during_sweep(tmp_path, old_output, sig, stage, workers, existing):
    out = tmp_path / "out" / "sweep.nc"
    out.parent.mkdir()
    if existing:
        out.write_bytes(old_output)
        before = digest(out)
    pause = tmp_path / "pause"
    pause.mkdir()
    args = ["sweep", SPRINT, *GRID, "-o", str(out), "--quiet", "--chunk-size", "4", "--output", "displacement"]
    if workers:
        args += ["--workers", str(workers)]
    proc, tag = start(args, tmp_path, pause, stage)
    wait_paused(proc, pause)
    os.kill(proc.pid, sig)
    code, _, err = finish(proc)

    assert code == EXIT[sig], err
    assert "Traceback" not in err and "internal error" not in err, err
    assert wait_no_tagged(tag) == [], "orphan processes left"
    assert shm_leftovers(proc.pid) == [], "shared memory left in /dev/shm"
    # the final name holds the old file untouched, or a complete new one, or (no old) nothing
    if out.exists():
        if existing and digest(out) == before:
            pass
        else:
            assert _complete_new(out)
    else:
        assert not existing, "the old output was removed"
    others = [p.name for p in out.parent.iterdir() if p != out]
    if sig == signal.SIGKILL:  # no chance to clean up: only a file named as incomplete may remain
        assert all(INCOMPLETE_MARK in name for name in others), others
    else:
        assert others == [], others
    if sig != signal.SIGKILL:
        assert "interrupted" in err or "terminated" in err, err


def test_ctrl_c_to_the_whole_group_with_workers(tmp_path):
    """Ctrl-C in a terminal signals the whole process group, workers included."""
    out = tmp_path / "sweep.nc"
    pause = tmp_path / "pause"
    pause.mkdir()
    proc, tag = start(["sweep", SPRINT, *GRID, "-o", str(out), "--quiet", "--chunk-size", "4",
                       "--output", "displacement", "--workers", "2"], tmp_path, pause, "computing")
    wait_paused(proc, pause)
    os.killpg(proc.pid, signal.SIGINT)
    code, _, err = finish(proc)
    assert code == 130, err
    assert "Traceback" not in err, err
    assert wait_no_tagged(tag) == []
    assert shm_leftovers(proc.pid) == []
    assert not out.exists()


def test_resumed_write_completes(tmp_path, old_output):
    """The hook itself changes nothing: resumed, the sweep replaces the old file with the new."""
    out = tmp_path / "sweep.nc"
    out.write_bytes(old_output)
    pause = tmp_path / "pause"
    pause.mkdir()
    proc, tag = start(["sweep", SPRINT, *GRID, "-o", str(out), "--quiet", "--chunk-size", "4",
                       "--output", "displacement", "--workers", "2"], tmp_path, pause, "after")
    info = wait_paused(proc, pause)
    assert digest(out) == digest_bytes(old_output)  # not touched while the new one is written
    tmp_name = Path(info.splitlines()[-1])
    assert tmp_name.parent == out.parent and INCOMPLETE_MARK in tmp_name.name and tmp_name.exists()
    (pause / "resume").write_text("")
    code, stdout, err = finish(proc)
    assert code == 0, err
    assert _complete_new(out)
    assert not tmp_name.exists()
    assert wait_no_tagged(tag) == []


def digest_bytes(data: bytes) -> str:
    import hashlib

    return hashlib.sha256(data).hexdigest()


def test_parent_killed_workers_end_and_free_shared_memory(tmp_path):
    """SIGKILL of the parent mid-sweep: the workers notice, remove the shared files, exit."""
    pause = tmp_path / "pause"
    pause.mkdir()
    proc, tag = start(["sweep", SPRINT, "--grid", "theta=0:20deg:4", "--grid", "psi=0:270deg:8",
                       "--set", "p_z=875mm", "-o", str(tmp_path / "s.nc"), "--quiet", "--chunk-size", "8",
                       "--workers", "2"], tmp_path, pause, "computing")
    wait_paused(proc, pause)
    shm = list(Path("/dev/shm").glob(f"pkm_ked_sweep_{proc.pid}_*")) if Path("/dev/shm").is_dir() else []
    assert shm, "the shared outputs should exist while the sweep runs"
    os.kill(proc.pid, signal.SIGKILL)
    code, _, _ = finish(proc)
    assert code == -signal.SIGKILL
    assert wait_no_tagged(tag) == []
    assert shm_leftovers(proc.pid) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_late_signal_is_not_swallowed(tmp_path, sig):
    """A signal after everything is written (the command about to return) still ends the
    process with 130 / 143, not 0; the output written is complete."""
    out = tmp_path / "sweep.nc"
    pause = tmp_path / "pause"
    pause.mkdir()
    proc, tag = start(["sweep", SPRINT, *GRID, "-o", str(out), "--quiet", "--chunk-size", "4",
                       "--output", "displacement"], tmp_path, pause, "finished")
    wait_paused(proc, pause)
    os.kill(proc.pid, sig)
    code, stdout, err = finish(proc)
    assert code == EXIT[sig], err
    assert "Traceback" not in err
    assert "wrote" in stdout and _complete_new(out)
    assert wait_no_tagged(tag) == []
