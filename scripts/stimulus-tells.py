#!/usr/bin/env python3
"""What the pipeline adds to a stimulus set, per category, from manifests alone (stdlib only).

    scripts/stimulus-tells.py SET [UNLOCKED_SET]

SET is a folder written by `natlab stimuli build`; UNLOCKED_SET, optional, the same protocol and
seed built with [stimuli.foot_lock] enabled = false, so the foot lock's own high-frequency power
can be compared clip for clip. Prints per category the medians of the odd/even-frame acceleration
ratio, bone-length CV (largest bone) and the largest bone error after conforming, the planted-foot
speeds, the share of velocity power above 8 Hz (locked and unlocked), the root offset p90 of the
foot lock, and the floor shift; and, per pair of categories, the AUC of the odd/even ratio alone
(0.5: the number tells nothing).
"""
import json
import os
import statistics
import sys


def load(folder):
    with open(os.path.join(folder, "manifest.json"), encoding="utf-8") as f:
        return json.load(f)


def by_category(manifest):
    out = {}
    for s in manifest["stimuli"]:
        out.setdefault(s["category"], []).append(s)
    return out


def percentile(values, q):
    v = sorted(values)
    if not v:
        return float("nan")
    k = (len(v) - 1) * q
    lo = int(k)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def auc(a, b):
    """P(a > b) + P(a = b)/2, folded so that 0.5 is no information and 1 is perfect."""
    wins = sum((x > y) + 0.5 * (x == y) for x in a for y in b)
    p = wins / (len(a) * len(b))
    return max(p, 1 - p)


def report(s, key):
    return s.get("steps", {}).get("report", {}).get(key, {})


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    cats = by_category(load(argv[1]))
    unlocked = by_category(load(argv[2])) if len(argv) == 3 else {}
    rows = [
        ("odd/even acceleration ratio", lambda s: s["cues"]["odd_even_acceleration_ratio"]),
        ("bone-length CV, largest bone", lambda s: s["cues"]["bone_length_cv_max"]),
        ("largest bone error after conform", lambda s: report(s, "conform").get("max_bone_error_after", float("nan"))),
        ("planted-foot speed m/s", lambda s: s["cues"]["planted_foot_speed_m_per_s"]),
        ("planted-foot vertical m/s", lambda s: s["cues"]["planted_foot_vertical_speed_m_per_s"]),
        (">8 Hz share", lambda s: s["cues"]["high_frequency_share"]),
        ("floor shift m", lambda s: report(s, "floor").get("shift_m", float("nan"))),
    ]
    order = [c for c in ("Orig", "Bln", "Gen") if c in cats]
    print("%-36s" % "median" + "".join("%12s" % c for c in order))
    print("%-36s" % "n" + "".join("%12d" % len(cats[c]) for c in order))
    for name, get in rows:
        print("%-36s" % name + "".join("%12.4f" % statistics.median(get(s) for s in cats[c]) for c in order))
    print("%-36s" % "foot-lock root offset p90 m" + "".join(
        "%12.4f" % percentile([report(s, "foot_lock").get("root_offset_max_m", 0.0) for s in cats[c]], 0.9)
        for c in order))
    if unlocked:
        print("%-36s" % ">8 Hz share, unlocked" + "".join(
            "%12.4f" % statistics.median(s["cues"]["high_frequency_share"] for s in unlocked[c]) for c in order))
        print("%-36s" % ">8 Hz share, locked / unlocked (mean)" + "".join(
            "%12.3f" % (statistics.mean(s["cues"]["high_frequency_share"] for s in cats[c]) /
                        statistics.mean(s["cues"]["high_frequency_share"] for s in unlocked[c])) for c in order))
    ratio = {c: [s["cues"]["odd_even_acceleration_ratio"] for s in cats[c]] for c in order}
    pairs = [(a, b) for a, b in (("Gen", "Orig"), ("Bln", "Orig"), ("Gen", "Bln")) if a in cats and b in cats]
    print("AUC of the odd/even ratio alone: " + ", ".join("%s-%s %.3f" % (a, b, auc(ratio[a], ratio[b])) for a, b in pairs))


if __name__ == "__main__":
    main(sys.argv)
