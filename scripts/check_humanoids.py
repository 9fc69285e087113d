#!/usr/bin/env python3
"""Checks `pfc dynamics` against Pinocchio on every humanoid URDF of example-robot-data.

    python3 scripts/check_humanoids.py [--states N] [--out scripts/check_humanoids.json]

Needs a venv with Pinocchio and example-robot-data (pinned below), and the `pfc` binary
(PFC_BIN, default target/release/pfc):

    python3 -m venv /var/tmp/venv-pin
    /var/tmp/venv-pin/bin/pip install pin==4.1.0 example-robot-data==6.0.0
    PFC_BIN=$CARGO_TARGET_DIR/release/pfc /var/tmp/venv-pin/bin/python scripts/check_humanoids.py

For each model it runs scripts/check_pfc_dynamics.py's check (random states, every output of
`pfc dynamics` against Pinocchio, relative tolerance 1e-9) and records the status, the worst
scaled error per output, and pfc's warnings (the inertia rule of dynamics/src/inertia_check.rs:
what Pinocchio accepts and physics does not is a warning, not a refusal). Writes them as JSON
(--out) and prints a Markdown table. Exits 1 if any model fails.

ABA (`aba`) is compared to max(1e-9, 10·cond(M)·eps) (its forward error is bounded by cond(M) times its
backward error, `aba residual`, checked at 1e-14), and only where the mass matrix is invertible: for a model with a joint that
moves nothing with inertia about its axis (pfc's `SingularJoint` warning), M is singular, and
Pinocchio's ABA divides by zero; there the check leaves `aba` out and says so.
"""

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_pfc_dynamics as check  # noqa: E402
import pinocchio_reference as ref  # noqa: E402

# One path a line below example-robot-data's `robots` folder; dynamics/tests/urdf_errors.rs
# loads the same list.
HUMANOIDS_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "example_robot_data_humanoids.txt")


def humanoids():
    with open(HUMANOIDS_FILE) as fh:
        return [line.strip() for line in fh if line.strip() and not line.startswith("#")]


def robots_dir():
    import site

    for p in site.getsitepackages():
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    return None


# pfc's warnings by kind: a phrase of the message (dynamics/src/error.rs), the kind's name.
# The first phrase that matches decides.
WARNING_KINDS = [
    ("negative mass", "negative mass"),
    ("but the body", "link not PSD"),
    ("not positive semi-definite", "not PSD"),
    ("mass matrix is singular", "singular joint"),
    ("triangle inequality", "triangle inequality"),
    ("but no mass", "inertia without mass"),
]


def warning_kinds(warnings):
    """`3 triangle inequality, 1 not PSD, …`: pfc's warnings counted by kind."""
    counts = {kind: 0 for _, kind in WARNING_KINDS}
    for w in warnings:
        kind = next((kind for phrase, kind in WARNING_KINDS if phrase in w), None)
        if kind is not None:
            counts[kind] += 1
    return ", ".join(f"{n} {k}" for k, n in counts.items() if n) or "none"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_humanoids.json"))
    args = ap.parse_args()
    root = robots_dir()
    if root is None:
        print("example-robot-data is not installed in this Python", file=sys.stderr)
        return 2
    from importlib.metadata import version

    rows = []
    for rel in humanoids():
        r = check.check(os.path.join(root, rel), args.states, verbose=False)
        singular = any("mass matrix is singular" in w for w in r["warnings"])
        if singular and "aba" in r["worst"]:
            # Pinocchio's and pfc's ABA both divide by a zero pivot: not a comparison.
            for key in ("aba", "aba residual"):
                r["worst"].pop(key, None)
                r["of_allowance"].pop(key, None)
            r["problems"] = [p for p in r["problems"] if "aba" not in p]
            r["aba"] = "not compared: M is singular"
            if r["status"] == "fail" and not r["problems"] and max(r["worst"].values(), default=0) <= 1e-9:
                # (every other output within the tolerance: the allowances are ABA's only)
                r["status"] = "pass"
        r["urdf"] = rel
        r["worst_error"] = max(r["worst"].values(), default=None)
        rows.append(r)
        print(f"{rel}: {r['status']}, worst {r['worst_error']}, {len(r['warnings'])} warnings", file=sys.stderr)
    doc = {
        "command": "python3 scripts/check_humanoids.py --states %d" % args.states,
        "tolerance": 1e-9,
        "pinocchio": ref.pin.__version__,
        "example-robot-data": version("example-robot-data"),
        "models": rows,
    }
    with open(args.out, "w") as fh:
        json.dump(doc, fh, indent=1)
    print("| model | nq | nv | Pinocchio | worst error | warnings |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        worst = "—" if r["worst_error"] is None else f"{r['worst_error']:.0e}"
        print(f"| `{r['urdf'].split('/')[-1]}` | {r['nq']} | {r['nv']} | {r['status']} | {worst} | "
              f"{warning_kinds(r['warnings'])} |")
    return 1 if any(r["status"] != "pass" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
