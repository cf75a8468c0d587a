#!/usr/bin/env python3
"""Print the Figure 5 metrics (summary.json `figure5.*`) of run folders side by side.

usage: figure5_table.py RUN_DIR [RUN_DIR...]   (the first column is the first folder)
"""
import json
import math
import sys

ROWS = [
    ("outcome", None, ""),
    ("alert_t", "figure5.alert_t", "s"),
    ("contact_t", "figure5.contact_t", "s"),
    ("commit_t", "figure5.commit_t", "s"),
    ("startup_end_t", "figure5.startup_end_t", "s"),
    ("contact speed", "figure5.contact_speed_m_per_s", "m/s"),
    ("impact force (20 ms)", "figure5.impact_force_n", "N"),
    ("peak force", "figure5.peak_force_n", "N"),
    ("overshoot", "figure5.overshoot", "%"),
    ("settling (5 %)", "figure5.settling_time_s", "s"),
    ("final force", "figure5.final_force_n", "N"),
    ("contact losses", "figure5.contact_losses", ""),
    ("longest loss", "figure5.longest_contact_loss_s", "s"),
    ("ripple (p-p)", "figure5.force_ripple_n", "N"),
]


def main(dirs):
    runs = []
    for d in dirs:
        try:
            with open(f"{d}/summary.json") as f:
                runs.append(json.load(f))
        except (OSError, ValueError) as e:
            print(f"figure5_table.py: {d}/summary.json: {e}", file=sys.stderr)
            return 1
    width = max(len(d) for d in dirs) + 2
    print(f"{'Figure 5':24}" + "".join(f"{d:>{width}}" for d in dirs))
    for label, key, unit in ROWS:
        cells = []
        for r in runs:
            if key is None:
                cells.append(str(r.get("outcome")))
                continue
            v = r.get("metrics", {}).get(key)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                cells.append("-")
            elif unit == "%":
                cells.append(f"{100 * v:.1f} %")
            else:
                cells.append(f"{v:.4g} {unit}".rstrip())
        print(f"{label:24}" + "".join(f"{c:>{width}}" for c in cells))
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))
