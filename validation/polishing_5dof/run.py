"""Regenerate this directory's REPORT.md and figures (same as `pkm-ked validate polishing-5dof`).

    python validation/polishing_5dof/run.py [--t-end 400] [--json out.json]
"""

from __future__ import annotations

import sys
from pathlib import Path

from pkm_ked.validation.report import run_cases


def main(argv: list[str]) -> int:
    json_path = Path(argv[argv.index("--json") + 1]) if "--json" in argv else None
    t_end = float(argv[argv.index("--t-end") + 1]) if "--t-end" in argv else None
    for line in run_cases(("polishing-5dof",), json_path=json_path, t_end=t_end,
                          progress=lambda m: print(m, file=sys.stderr)):
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
