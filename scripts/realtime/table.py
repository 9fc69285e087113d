#!/usr/bin/env python3
"""The real-time tables of docs/realtime.md from run summaries (`pfc-sim --json`,
`pfc demo --json`, or `tests/tests/realtime_quality.rs` with PFC_RT_JSON=DIR): the control
figures and the late steps, and the round trip stage by stage, each as the median over the
runs of a group, with the range (the worst run for the late steps and the jumps).

    python3 scripts/realtime/table.py RUNS [RUNS ...]           # the two tables
    python3 scripts/realtime/table.py --ranges RUNS [RUNS ...]  # per-run ranges
    python3 scripts/realtime/table.py --docs                    # every table of docs/realtime.md
    python3 scripts/realtime/table.py --pack DIR > results/realtime/NAME.jsonl

RUNS is a JSON Lines file of results/realtime/ (one run a line: {"file": NAME, "summary": {...}}),
a set's name (`alone` for results/realtime/alone.jsonl), or a directory of `*.json` summaries
(what PFC_RT_JSON=DIR writes; `--pack DIR` turns one into a JSON Lines file). A group is the
files' name without the trailing `-<k>.json` (e.g. `wall-one-process`).

`--ranges` prints, for each group, the range over its runs (smallest–largest) of the round
trip's p99, the sim's late wake's p99, the stale and fallback steps and each sensor's largest
force jump: the figures that the prose of docs/realtime.md quotes as ranges."""
import collections
import json
import pathlib
import re
import statistics
import sys

RESULTS = pathlib.Path(__file__).resolve().parents[2] / "results" / "realtime"

# The commands behind each table of docs/realtime.md, in the page's order: (arguments, which
# of the two tables, "control" or "stages").
DOC_TABLES = [
    (["before", "alone", "beside-a-build"], "control"),
    (["alone"], "stages"),
]


def runs_of(arg):
    """(file name, summary) of each run in a JSON Lines file, a set's name or a directory."""
    p = pathlib.Path(arg)
    if not p.exists() and (RESULTS / f"{arg}.jsonl").exists():
        p = RESULTS / f"{arg}.jsonl"
    if p.is_dir():
        return [(f.name, json.loads(f.read_text())) for f in sorted(p.glob("*.json"))]
    out = []
    for line in p.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            out.append((r["file"], r["summary"]))
    return out


def load(args):
    groups = collections.defaultdict(list)
    for a in args:
        for name, summary in runs_of(a):
            groups[re.sub(r"[-_]\d+$", "", pathlib.Path(name).stem)].append(summary)
    return groups


def rng(xs, fmt):
    xs = sorted(xs)
    if xs[0] == xs[-1]:
        return fmt.format(xs[0])
    return (fmt + " ({}–{})").format(statistics.median(xs), fmt.format(xs[0]), fmt.format(xs[-1]))


def span(xs, fmt):
    """smallest–largest, or the one value."""
    if not xs:
        return "–"
    lo, hi = fmt.format(min(xs)), fmt.format(max(xs))
    return lo if lo == hi else f"{lo}–{hi}"


def off_impact(runs):
    """The largest force jump away from impacts, for the runs that report it."""
    xs = [r["max_force_jump_off_impact_n"] for r in runs if "max_force_jump_off_impact_n" in r]
    return rng(xs, "{:.2f}") if xs else "–"


def control_table(groups):
    out = [
        "| runs | passed | normal-row force RMSE (N) | COM RMSE (mm) | largest force jump (N) | off impacts (N) | stale steps | oldest stale (periods) | fallback steps |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, runs in groups.items():
        links = [r["link"] for r in runs]
        out.append(
            f"| {name} ×{len(runs)} | {sum(r['passed'] for r in runs)}/{len(runs)} "
            f"| {rng([r['normal_force_rmse_n'] for r in runs], '{:.5f}')} "
            f"| {rng([r['com_rmse_mm'] for r in runs], '{:.4f}')} "
            f"| {rng([r['max_force_jump_n'] for r in runs], '{:.2f}')} "
            f"| {off_impact(runs)} "
            f"| {rng([l['stale_torque_steps'] for l in links], '{:.0f}')} "
            f"| {max((l['max_stale_periods'] for l in links if 'max_stale_periods' in l), default='–')} "
            f"| {rng([l['fallback_steps'] for l in links], '{:.0f}')} |"
        )
    return out


STAGES = [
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


def stage_table(groups):
    """The stages' table, for the groups whose runs all report the stages (else empty)."""
    names = [n for n, runs in groups.items() if all("encode_us" in r["link"] for r in runs)]
    if not names:
        return []
    out = [
        "| stage, µs (median over runs of p50 / p99) | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for what, key in STAGES:
        cells = []
        for n in names:
            ls = [r["link"][key] for r in groups[n] if key in r["link"]]
            if not ls:
                cells.append("")
                continue
            p50 = statistics.median(l["p50"] for l in ls)
            p99 = statistics.median(l["p99"] for l in ls)
            cells.append(f"{p50:.0f} / {p99:.0f}")
        out.append(f"| {what} | " + " | ".join(cells) + " |")
    cells = []
    for n in names:
        p99 = [r["link"]["round_trip_us"]["p99"] for r in groups[n]]
        cells.append(f"{sum(x <= 500 for x in p99)} of {len(p99)}")
    out.append("| runs whose round-trip p99 is 500 µs or less | " + " | ".join(cells) + " |")
    return out


def ranges_table(groups):
    out = [
        "| runs | passed | round-trip p99 (µs) | the sim's late wake, p99 (µs) | stale steps | fallback steps | largest force jump by sensor (N) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, runs in groups.items():
        links = [r["link"] for r in runs]
        sensors = collections.defaultdict(list)
        for r in runs:
            for sensor, jump in r.get("max_force_jump_by_sensor_n", []):
                sensors[sensor].append(jump)
        jumps = ", ".join(f"{s} {span(j, '{:.2f}')}" for s, j in sensors.items()) or "–"
        out.append(
            f"| {name} ×{len(runs)} | {sum(r['passed'] for r in runs)}/{len(runs)} "
            f"| {span([l['round_trip_us']['p99'] for l in links], '{:.0f}')} "
            f"| {span([l['wake_late_us']['p99'] for l in links if 'wake_late_us' in l], '{:.0f}')} "
            f"| {span([l['stale_torque_steps'] for l in links], '{:.0f}')} "
            f"| {span([l['fallback_steps'] for l in links], '{:.0f}')} "
            f"| {jumps} |"
        )
    return out


def tables(groups):
    out = control_table(groups)
    stages = stage_table(groups)
    if stages:
        out += [""] + stages
    return out


def pack(d):
    for p in sorted(pathlib.Path(d).glob("*.json")):
        print(json.dumps({"file": p.name, "summary": json.loads(p.read_text())}, ensure_ascii=False))


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    if args[0] == "--pack":
        for d in args[1:]:
            pack(d)
    elif args[0] == "--ranges":
        print("\n".join(ranges_table(load(args[1:]))))
    elif args[0] == "--docs":
        for i, (sets, which) in enumerate(DOC_TABLES):
            groups = load(sets)
            rows = control_table(groups) if which == "control" else stage_table(groups)
            if i:
                print()
            print(f"<!-- python3 scripts/realtime/table.py {' '.join(sets)}: the {which} table -->")
            print("\n".join(rows))
    else:
        print("\n".join(tables(load(args))))


if __name__ == "__main__":
    main()
