"""Batched vs single-call cost of the beam-element matrices (K and M together).

    .venv/bin/python benchmarks/elements.py [--n 100000] [--singles 2000]

For each kind: one batched call over n elements with per-element properties, against a
Python loop of single calls. The loop is subsampled (``--singles`` calls, timed, scaled to
n) and says so. Both are measured in the same run; report ratios, not absolute times.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pkm_ked.elements import KINDS, beam_matrices_from_properties


def _properties(n: int, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.uniform(0.05, 2, n), rng.uniform(5e10, 3e11, n), rng.uniform(2e10, 1e11, n),
            rng.uniform(1e3, 9e3, n), rng.uniform(1e-4, 1e-2, n), rng.uniform(1e-9, 1e-5, n),
            rng.uniform(1e-9, 1e-5, n), rng.uniform(1e-9, 1e-5, n), rng.uniform(1e-9, 2e-5, n),
            rng.uniform(0.5, 1, n), rng.uniform(0.5, 1, n)]


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="elements in the batch")
    parser.add_argument("--singles", type=int, default=2000, help="single calls timed (scaled to n)")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    props = _properties(args.n, rng)
    idx = rng.choice(args.n, size=min(args.singles, args.n), replace=False)
    singles = [[float(p[i]) for p in props] for i in idx]

    print(f"beam element matrices (K and M), {args.n} elements, per-element properties; "
          f"best of {args.repeat}")
    print(f"single calls: {len(idx)} timed and scaled to {args.n} (subsampled loop)")
    print(f"{'kind':<16} {'batched/element':>16} {'single call':>13} {'loop/batched':>13}")
    for kind in KINDS:
        t_batch = _best(lambda: beam_matrices_from_properties(kind, *props), args.repeat)

        def loop():
            for s in singles:
                beam_matrices_from_properties(kind, *s)

        t_loop = _best(loop, args.repeat) * args.n / len(idx)
        print(f"{kind:<16} {t_batch / args.n * 1e9:>13.0f} ns {t_loop / args.n * 1e6:>10.1f} us "
              f"{t_loop / t_batch:>12.0f}x")
    print("ratios are machine dependent; absolute times are for this run only")


if __name__ == "__main__":
    main()
