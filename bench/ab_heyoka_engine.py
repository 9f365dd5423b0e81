"""The CPU time per full-spectrum family member of two versions of the heyoka engine, in one process.

Target (a) of issue 9's "Families" performance (a loop over ``simulate`` ≥ 50× the engine, CPU per
member), measured for a baseline version of ``hybridroute/family/heyoka_engine.py`` (e.g. main's:
``git show main:hybridroute/family/heyoka_engine.py > /tmp/base_engine.py``) and this checkout's,
interleaved with the simulate loop of bench/bench_heyoka.py's part (b) on the same 100 × 100 SLIP
grid: each run times the baseline, a slice of the simulate sample and this checkout's engine (the
order reversed every other run), so a change of the machine's load weighs on all three alike.
The baseline file is loaded as a module of the ``hybridroute.family`` package, so the rest of the
package is this checkout's for both: only the engine differs. Prints the medians, the ratios per run
and whether the members agree (bit for bit, or the largest differences).

Run:  python bench/ab_heyoka_engine.py BASELINE_ENGINE.py [--runs 12]
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("baseline", help="a version of hybridroute/family/heyoka_engine.py")
    ap.add_argument("--runs", type=int, default=12)
    args = ap.parse_args()

    import hybridroute as hr
    import hybridroute.family.heyoka_engine as current
    from hybridroute.analysis.simulate import simulate
    from hybridroute.numeric.compile import compiled_model
    from hybridroute.poincare.spectrum import eigen_distance
    from hybridroute.symbolic.routh import reduce_spec

    spec = importlib.util.spec_from_file_location("hybridroute.family._baseline_engine", args.baseline)
    assert spec is not None and spec.loader is not None
    base = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = base
    spec.loader.exec_module(base)

    system = reduce_spec(hr.load_spec(str(ROOT / "specs/slip.yaml")))
    model = compiled_model(system)
    options = dataclasses.replace(model.options, periods=1)
    grid = [{"xi": float(x), "phi_dot": float(p)} for x in np.linspace(0.85, 0.95, 100)
            for p in np.linspace(0.8, 1.4, 100)]
    subset = grid[::25]
    sample = [grid[i] for i in np.linspace(0, len(grid) - 1, 200).astype(int)]
    engines = {"baseline": base.HeyokaEngine(system), "this checkout": current.HeyokaEngine(system)}
    members = {}
    for k, e in engines.items():
        e.local.build(min(options.rtol, options.atol))
        members[k] = e.evaluate(model, subset, options)
    a, b = members.values()
    if all(x == y for x, y in zip(a, b, strict=True)):
        print(f"members: identical ({len(a)})")
    else:
        eig = max(eigen_distance(np.array([complex(*v) for v in x.eigenvalues]),
                                 np.array([complex(*v) for v in y.eigenvalues])) for x, y in zip(a, b, strict=True))
        rel = {f: max(abs(getattr(x, f) - getattr(y, f)) / abs(getattr(x, f)) for x, y in zip(a, b, strict=True))
               for f in ("t_impact", "period", "tolerance")}
        same = all((x.outcome, x.verdict, x.Lambda0, x.Lambda1) == (y.outcome, y.verdict, y.Lambda0, y.Lambda1)
                   for x, y in zip(a, b, strict=True))
        print(f"members differ: outcome, verdict, Lambda0, Lambda1 {'the same' if same else 'DIFFERENT'}; largest "
              f"eigenvalue distance {eig:.1e}; relative {', '.join(f'{k} {v:.1e}' for k, v in rel.items())}")
    rows: dict[str, list[float]] = {"baseline": [], "simulate": [], "this checkout": []}
    for r in range(args.runs):
        order = ["baseline", "simulate", "this checkout"]
        for k in order if r % 2 == 0 else order[::-1]:
            cpu = time.process_time()
            if k == "simulate":
                part = sample[r::args.runs]
                for p in part:
                    simulate(model, periods=1, fixed_point=p)
                rows[k].append((time.process_time() - cpu) / len(part) * 1e3)
            else:
                engines[k].evaluate(model, subset, options)
                rows[k].append((time.process_time() - cpu) / len(subset) * 1e3)
    for k, v in rows.items():
        print(f"{k}: median {np.median(v):.3f} ms CPU per member (runs {', '.join(f'{x:.3f}' for x in v)})")
    for k in engines:
        ratio = [s / e for s, e in zip(rows["simulate"], rows[k], strict=True)]
        print(f"simulate / {k}: median {np.median(ratio):.1f}x (runs {', '.join(f'{x:.0f}' for x in ratio)})")
    ratio = [x / y for x, y in zip(rows["baseline"], rows["this checkout"], strict=True)]
    print(f"baseline / this checkout: median {np.median(ratio):.3f} (runs {', '.join(f'{x:.2f}' for x in ratio)})")


if __name__ == "__main__":
    main()
