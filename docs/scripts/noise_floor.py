"""Noise floor of the Fig. 5 correspondence-free run: constant vs adaptive gain.

Runs the built-in ``paper-fig5-noise`` scenario (0.5 px noise, adaptive gain) and
the same run with the paper's constant gain 0.5, for seeds 0-9, and prints a
Markdown table of the final pose error and the RMS camera-position error over
the last 1000 steps.  Usage: ``python docs/scripts/noise_floor.py``.
"""

from __future__ import annotations

import numpy as np
from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
from fsvs.sim import simulate


def run(seed: int, adaptive: bool) -> tuple[float, float, float]:
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-noise"))
    data["seed"] = seed
    if not adaptive:
        del data["adaptive_gain"]
        data["gain"] = 0.5
    r = simulate(scenario_from_dict(data))
    cdMc = np.einsum("ij,tjk->tik", r.cdMo, np.linalg.inv(r.poses[-1000:]))
    steady = float(np.sqrt(np.mean(np.sum(cdMc[:, :3, 3] ** 2, axis=1))))
    return r.final_translation_error_m, r.final_rotation_error_deg, steady


def main() -> None:
    print("| gain | seed | final error (mm) | final error (deg) | RMS last 1000 steps (mm) |")
    print("|---|---|---|---|---|")
    for adaptive in (False, True):
        finals = []
        for seed in range(10):
            t, r, steady = run(seed, adaptive)
            finals.append(t)
            label = "adaptive 0.5 -> 0.1" if adaptive else "constant 0.5"
            print(f"| {label} | {seed} | {t * 1e3:.2f} | {r:.3f} | {steady * 1e3:.2f} |")
        print(
            f"| **{'adaptive' if adaptive else 'constant'}: max / median** | | "
            f"**{max(finals) * 1e3:.2f} / {np.median(finals) * 1e3:.2f}** | | |"
        )


if __name__ == "__main__":
    main()
