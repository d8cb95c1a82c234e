"""The encounter-model table of README.md and docs/encounters.md: every law, sensors ideal and camera-good,
the four mitll-* specs, NMAC and LoWC risk ratios with 95 % CIs.

    python benchmarks/encounter_table.py --n 100000 --out losca-out/encounter-table

runs ``losca compare SPEC --laws LAWS --sensor S --n N --seed 1`` for each spec and sensor (about 2 min
each on the 2-core machine at N = 10^5), then prints the Markdown table from the ``compare.json`` files;
``--table-only`` reprints it from an earlier run, ``--compact`` as README's one-row-per-law table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

SPECS = ("mitll-fwse-v1", "mitll-fwme-v1", "mitll-rotorcraft-v1", "mitll-uncor-v1")
SENSORS = ("ideal", "camera-good")
LAWS = "paper,mirrored,biased,adaptive,velocity-obstacle,mvp"


def _cell(value, ci) -> str:
    if value is None or value != value:
        return "n/a"
    return f"{value:.3g} [{ci[0]:.3g}, {ci[1]:.3g}]"


def table(out: Path) -> str:
    runs = {(spec, sensor): json.loads((out / f"{spec}-{sensor}" / "compare.json").read_text()) for spec in SPECS for sensor in SENSORS}
    first = next(iter(runs.values()))
    lines = [
        f"NMAC risk ratio, LoWC risk ratio [95 % CI], induced NMACs (weighted); {first['n']} encounters per spec, seed {first['seed']}.",
        "",
        "| spec | sensor | law | kind | NMAC RR | LoWC RR | induced NMACs | ESS |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (spec, sensor), run in runs.items():
        for law, s in run["laws"].items():
            kind = "full-info" if s["full_info"] else "LOS-only"
            lines.append(
                f"| `{spec}` | {sensor} | `{law}` | {kind} | {_cell(s['risk_ratio'], s['risk_ratio_ci'])} "
                f"| {_cell(s['lowc_risk_ratio'], s['lowc_risk_ratio_ci'])} | {s['induced_nmac']:.3g} | {s['effective_sample_size']:.0f} |"
            )
    return "\n".join(lines)


def compact(out: Path) -> str:
    """README's table: one row per law, one column per spec; each cell NMAC RR [CI] / LoWC RR, ideal then camera-good."""
    runs = {(spec, sensor): json.loads((out / f"{spec}-{sensor}" / "compare.json").read_text()) for spec in SPECS for sensor in SENSORS}
    laws = list(next(iter(runs.values()))["laws"])
    head = "| law | kind | " + " | ".join(f"`{spec}` {sensor}" for spec in SPECS for sensor in SENSORS) + " |"
    lines = [head, "|---|---|" + "---|" * (len(SPECS) * len(SENSORS))]
    for law in laws:
        cells = []
        for spec in SPECS:
            for sensor in SENSORS:
                s = runs[(spec, sensor)]["laws"][law]
                cells.append(f"{s['risk_ratio']:.2f} [{s['risk_ratio_ci'][0]:.2f}, {s['risk_ratio_ci'][1]:.2f}] / {s['lowc_risk_ratio']:.2f}")
        kind = "full-info" if runs[(SPECS[0], SENSORS[0])]["laws"][law]["full_info"] else "LOS-only"
        lines.append(f"| `{law}` | {kind} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("losca-out/encounter-table"))
    parser.add_argument("--table-only", action="store_true")
    parser.add_argument("--compact", action="store_true", help="print README's one-row-per-law table instead")
    args = parser.parse_args()
    if not args.table_only:
        for spec in SPECS:
            for sensor in SENSORS:
                start = time.perf_counter()
                command = [sys.executable, "-m", "losca", "compare", spec, "--laws", LAWS, "--sensor", sensor, "--n", str(args.n),
                           "--seed", str(args.seed), "--out", str(args.out / f"{spec}-{sensor}"), "--force", "--json"]  # fmt: skip
                subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
                print(f"{spec} {sensor}: {time.perf_counter() - start:.0f} s", file=sys.stderr)
    print(compact(args.out) if args.compact else table(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
