"""Lines of code of the static pipeline (kinematics + assembly + solvers + condensation) at
one or more commits, counted the same way for each.

The pipeline is every ``pkm_ked/{kinematics,assembly,solvers}/**.py`` (and a root-level
``pkm_ked/condense*.py``, where older commits kept it), without the dynamics modules
``solvers/dynamics.py`` and ``solvers/matrices*.py``. Three counts per commit: physical lines
(``wc -l``), non-blank lines, and code lines (lines holding a token that is neither a comment
nor a docstring).

Run: ``python benchmarks/loc.py [REV ...]`` (default: ``d64ed42 HEAD``); the last column is
the change against the first REV.
"""

from __future__ import annotations

import io
import re
import subprocess
import sys
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_SELECT = re.compile(r"^pkm_ked/(kinematics/|assembly/|solvers/|condense[^/]*\.py$)")
_LEFT_OUT = re.compile(r"^pkm_ked/solvers/(dynamics|matrices[^/]*)\.py$")


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout


def pipeline_files(rev: str) -> list[str]:
    names = _git("ls-tree", "-r", "--name-only", rev, "pkm_ked").split()
    return [f for f in names if f.endswith(".py") and _SELECT.match(f) and not _LEFT_OUT.match(f)]


def code_lines(src: str) -> int:
    """Lines holding a token other than a comment or a docstring (a string statement)."""
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENCODING, tokenize.ENDMARKER}
    starts = {tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.NL}
    rows: set[int] = set()
    prev = None
    for t in tokenize.generate_tokens(io.StringIO(src).readline):
        if t.type in skip:
            if t.type != tokenize.COMMENT:
                prev = t
            continue
        if t.type == tokenize.STRING and (prev is None or prev.type in starts):
            prev = t  # a docstring or a bare string statement
            continue
        rows.update(range(t.start[0], t.end[0] + 1))
        prev = t
    return len(rows)


def count(rev: str) -> tuple[int, int, int, int]:
    files = pipeline_files(rev)
    total = nonblank = code = 0
    for f in files:
        src = _git("show", f"{rev}:{f}")
        lines = src.splitlines()
        total += len(lines)
        nonblank += sum(1 for line in lines if line.strip())
        code += code_lines(src)
    return len(files), total, nonblank, code


def main(argv: list[str]) -> None:
    revs = argv or ["d64ed42", "HEAD"]
    print(f"{'commit':>12} {'files':>6} {'lines':>7} {'nonblank':>9} {'code':>6}  lines vs {revs[0]}")
    first = None
    for rev in revs:
        n, total, nonblank, code = count(rev)
        first = total if first is None else first
        short = _git("rev-parse", "--short", rev).strip()
        print(f"{short:>12} {n:6d} {total:7d} {nonblank:9d} {code:6d}  {100.0 * (total - first) / first:+.1f} %")


if __name__ == "__main__":
    main(sys.argv[1:])
