"""``python -m pkm_ked._derive [--out DIR]``: regenerate pkm_ked/elements/_generated.py.

Without --out the committed file is overwritten; with --out DIR the file is written as
DIR/_generated.py (used by the regeneration test). Output is deterministic.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import generate

DEFAULT_TARGET = Path(__file__).resolve().parents[1] / "elements" / "_generated.py"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pkm_ked._derive", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="directory to write _generated.py into (default: the package's elements/)")
    args = parser.parse_args(argv)
    target = DEFAULT_TARGET if args.out is None else args.out / "_generated.py"
    target.parent.mkdir(parents=True, exist_ok=True)
    # newline="\n" keeps the bytes identical on every platform (the test compares them).
    target.write_text(generate(), encoding="utf-8", newline="\n")
    print(f"wrote {target}")  # a CLI, not the library: printing is its job
    return 0


if __name__ == "__main__":
    sys.exit(main())
