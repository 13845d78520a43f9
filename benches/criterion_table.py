"""Markdown tables of criterion medians from ``target/criterion`` (after ``cargo bench``).

One table per benchmark group, one row per bench, one column per N: the median
(criterion's ``median.point_estimate`` of ``new/estimates.json``), in µs.

Run: ``python3 benches/criterion_table.py [target/criterion]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def medians(root: Path) -> dict[str, dict[str, dict[int, float]]]:
    """group -> bench -> N -> median (ns)."""
    out: dict[str, dict[str, dict[int, float]]] = {}
    for est in sorted(root.glob("*/*/*/new/estimates.json")):
        n_dir = est.parent.parent
        bench_dir, group_dir = n_dir.parent, n_dir.parent.parent
        try:
            n = int(n_dir.name)
        except ValueError:
            continue
        ns = json.loads(est.read_text())["median"]["point_estimate"]
        out.setdefault(group_dir.name, {}).setdefault(bench_dir.name, {})[n] = ns
    return out


def fmt(ns: float) -> str:
    us = ns / 1000.0
    return f"{us:.3f}" if us < 10 else f"{us:.1f}" if us < 1000 else f"{us:.0f}"


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    for group, benches in medians(root).items():
        sizes = sorted({n for per_n in benches.values() for n in per_n})
        print(f"\n#### `{group}` (median, µs)\n")
        print("| bench | " + " | ".join(f"N={n}" for n in sizes) + " |")
        print("|---" * (len(sizes) + 1) + "|")
        for bench, per_n in benches.items():
            cells = [fmt(per_n[n]) if n in per_n else "–" for n in sizes]
            print(f"| {bench} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
