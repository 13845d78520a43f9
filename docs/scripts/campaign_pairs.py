"""Compare two methods of a campaign trial by trial, from its trials.csv.

Prints the success rate of every method, then for methods A and B (run from the
same starts, docs/campaign.md) how many trials both converged, A only, B only and
neither, and the starts (tilt, in-plane angle, blob seed, ...) of the trials where
A converged and B did not.  Success = status ``converged``.

trials.csv does not record the shift estimates.  With ``--replay CAMPAIGN`` (a
campaign file or built-in name, the one that wrote trials.csv) the "A only" runs of
B are simulated again (``fsvs.campaign.trial_scenario_dict``; the runs are
deterministic, so they end as in the table) and their true, first and final shift
(correspondence-free only) are printed too.

Run from the repository root:

    python docs/scripts/campaign_pairs.py out/random-blobs-inplane180/trials.csv \\
        --a ibvs --b correspondence-free
    python docs/scripts/campaign_pairs.py out/random-blobs-inplane180/trials.csv \\
        --a ibvs --b correspondence-free --replay random-blobs-inplane180
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict


def replay(campaign_name: str, method: str, trials: list[int]) -> dict[int, tuple[str, str]]:
    """Trial -> (status, "true/first/final" shift or "-") of ``method``'s replayed runs."""
    from fsvs.campaign import load_campaign, sample_start, trial_scenario_dict
    from fsvs.config import scenario_from_dict
    from fsvs.sim import simulate

    campaign = load_campaign(campaign_name)
    out = {}
    for trial in trials:
        data = trial_scenario_dict(campaign, sample_start(campaign, trial), method)
        result = simulate(scenario_from_dict(data))
        s = result.shift
        shift = f"{s['true']}/{s['first']}/{s['final']}" if s is not None else "-"
        out[trial] = (result.status, shift)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials_csv", help="a campaign's trials.csv")
    parser.add_argument("--a", default="ibvs", help="method A (default: ibvs)")
    parser.add_argument(
        "--b", default="correspondence-free", help="method B (default: correspondence-free)"
    )
    parser.add_argument("--replay", metavar="CAMPAIGN", help="replay B's failures for shifts")
    args = parser.parse_args()

    with open(args.trials_csv, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    by_trial: dict[int, dict[str, dict[str, str]]] = defaultdict(dict)
    for row in rows:
        by_trial[int(row["trial"])][row["method"]] = row

    print("| method | runs | converged | success |")
    print("|---|---:|---:|---:|")
    for method in dict.fromkeys(r["method"] for r in rows):
        runs = [r for r in rows if r["method"] == method]
        ok = sum(r["status"] == "converged" for r in runs)
        print(f"| {method} | {len(runs)} | {ok} | {100.0 * ok / len(runs):.1f} % |")

    counts = {"both": 0, "A only": 0, "B only": 0, "neither": 0}
    a_only = []
    for trial, methods in sorted(by_trial.items()):
        if args.a not in methods or args.b not in methods:
            raise SystemExit(f"trial {trial} lacks a run of {args.a} or {args.b}")
        a_ok = methods[args.a]["status"] == "converged"
        b_ok = methods[args.b]["status"] == "converged"
        key = ("both" if b_ok else "A only") if a_ok else ("B only" if b_ok else "neither")
        counts[key] += 1
        if key == "A only":
            a_only.append(trial)
    print(f"\nA = {args.a}, B = {args.b}, {len(by_trial)} trials\n")
    print("| both converged | A only | B only | neither |")
    print("|---:|---:|---:|---:|")
    print(f"| {counts['both']} | {counts['A only']} | {counts['B only']} | {counts['neither']} |")

    if not a_only:
        print(f"\n{args.b} failed nowhere where {args.a} converged (nothing to replay).")
        return
    replayed = replay(args.replay, args.b, a_only) if args.replay else {}
    print(f"\n{args.b} failed where {args.a} converged ({len(a_only)} trials):\n")
    head = "| trial | tilt (deg) | in-plane (deg) | distance (m) | blob seed | B status | message |"
    rule = "|---:|---:|---:|---:|---:|---|---|"
    if replayed:
        head += " replayed status | shift true/first/final |"
        rule += "---|---|"
    print(head)
    print(rule)
    for trial in a_only:
        b = by_trial[trial][args.b]
        cells = [
            str(trial),
            f"{float(b['tilt_deg']):.1f}",
            f"{float(b['inplane_deg']):.1f}",
            f"{float(b['distance_m']):.3f}",
            b["target_seed"] or "base",
            b["status"],
            b["message"],
        ]
        if replayed:
            cells += list(replayed[trial])
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
