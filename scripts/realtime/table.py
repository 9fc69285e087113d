#!/usr/bin/env python3
"""The README's real-time tables from run summaries (`pfc-sim --json`, `pfc demo --json`, or
`tests/tests/realtime_quality.rs` with PFC_RT_JSON=DIR): the control figures and the late
steps, and the round trip stage by stage, each as the median over the runs of a group, with
the range (the worst run for the late steps and the jumps).

    python3 scripts/realtime/table.py DIR [DIR ...]

A group is the files' name without the trailing `-<k>.json` (e.g. `wall-one-process`)."""
import collections
import json
import pathlib
import re
import statistics
import sys


def load(dirs):
    groups = collections.defaultdict(list)
    for d in dirs:
        for p in sorted(pathlib.Path(d).glob("*.json")):
            name = re.sub(r"[-_]\d+$", "", p.stem)
            groups[name].append(json.loads(p.read_text()))
    return groups


def rng(xs, fmt):
    xs = sorted(xs)
    if xs[0] == xs[-1]:
        return fmt.format(xs[0])
    return (fmt + " ({}–{})").format(statistics.median(xs), fmt.format(xs[0]), fmt.format(xs[-1]))


def off_impact(runs):
    """The largest force jump away from impacts, for the runs that report it."""
    xs = [r["max_force_jump_off_impact_n"] for r in runs if "max_force_jump_off_impact_n" in r]
    return rng(xs, "{:.2f}") if xs else "–"


def main():
    groups = load(sys.argv[1:])
    print("| runs | passed | normal-row force RMSE (N) | COM RMSE (mm) | largest force jump (N) | off impacts (N) | stale steps | oldest stale (periods) | fallback steps |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, runs in groups.items():
        links = [r["link"] for r in runs]
        print(
            f"| {name} ×{len(runs)} | {sum(r['passed'] for r in runs)}/{len(runs)} "
            f"| {rng([r['normal_force_rmse_n'] for r in runs], '{:.5f}')} "
            f"| {rng([r['com_rmse_mm'] for r in runs], '{:.4f}')} "
            f"| {rng([r['max_force_jump_n'] for r in runs], '{:.2f}')} "
            f"| {off_impact(runs)} "
            f"| {rng([l['stale_torque_steps'] for l in links], '{:.0f}')} "
            f"| {max((l['max_stale_periods'] for l in links if 'max_stale_periods' in l), default='–')} "
            f"| {rng([l['fallback_steps'] for l in links], '{:.0f}')} |"
        )
    stages = [
        ("sim: encode the state", "encode_us"),
        ("sim: put it (the call)", "publish_us"),
        ("up: stamp → the service's callback (encode and put included)", "up_us"),
        ("service: callback → torque stamped (decode, checks, step, certificate)", "service_us"),
        ("  of which the control step", "step_us"),
        ("down: stamp → the sim's callback (encode, put, zenoh)", "down_us"),
        ("sim: decode the torque", "decode_us"),
        ("sim: hand it to the sim's thread", "handoff_us"),
        ("round trip: state put → torque received", "round_trip_us"),
        ("the sim's step starts late", "wake_late_us"),
    ]
    names = [n for n, runs in groups.items() if all("encode_us" in r["link"] for r in runs)]
    if not names:
        return
    print()
    print("| stage, µs (median over runs of p50 / p99) | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for what, key in stages:
        cells = []
        for n in names:
            ls = [r["link"][key] for r in groups[n] if key in r["link"]]
            if not ls:
                cells.append("")
                continue
            p50 = statistics.median(l["p50"] for l in ls)
            p99 = statistics.median(l["p99"] for l in ls)
            cells.append(f"{p50:.0f} / {p99:.0f}")
        print(f"| {what} | " + " | ".join(cells) + " |")
    cells = []
    for n in names:
        p99 = [r["link"]["round_trip_us"]["p99"] for r in groups[n]]
        cells.append(f"{sum(x <= 500 for x in p99)} of {len(p99)}")
    print("| runs whose round-trip p99 is 500 µs or less | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
