"""Reference solutions for pfc's QP solver (service/src/qp/), from PyPI's `quadprog`.

`quadprog` (Turlach's Fortran implementation of Goldfarb–Idnani) solves
    min ½ xᵀGx − aᵀx   s.t.  Cᵀx ≥ b.
pfc's solver takes min ½xᵀHx + gᵀx s.t. C x ≥ d, so H = G, g = −a, C = Cᵀ, d = b.

Problems: random strictly convex H (A Aᵀ + δI, some ill-conditioned), random constraints made
feasible around a random point (so a known share is active at the optimum), a few with
redundant, parallel or degenerate constraints, and infeasible ones (x ≥ 1 and −x ≥ 0 along a
random direction). Writes service/tests/fixtures/qp_quadprog.json, which service/tests/qp.rs
reads (160 cases: 150 feasible, 147 of them solved by quadprog).

Run from the repository root, in a venv with the pinned versions (quadprog 0.1.14, numpy 2.4.6;
Python 3.11 here), which reproduce the committed file byte for byte:

    python3 -m venv /var/tmp/venv-qp && /var/tmp/venv-qp/bin/pip install quadprog==0.1.14 numpy==2.4.6
    /var/tmp/venv-qp/bin/python scripts/qp/make_fixtures.py
    git diff --stat service/tests/fixtures/qp_quadprog.json   # nothing: the fixtures are these
"""

import json
import pathlib

import numpy as np
import quadprog

rng = np.random.default_rng(20261216)
out = []


def add(name, H, g, C, d, feasible=True):
    n = H.shape[0]
    m = C.shape[0]
    case = {
        "name": name,
        "n": n,
        "m": m,
        "h": H.T.reshape(-1).tolist(),  # column-major
        "g": g.tolist(),
        "c": C.reshape(-1).tolist(),  # row-major
        "d": d.tolist(),
        # Known by construction (a feasible point was used to build d, or not).
        "feasible": feasible,
    }
    try:
        if m > 0:
            x, f, _, _, lag, iact = quadprog.solve_qp(H, -g, C.T.copy(), d)
        else:
            x, f, _, _, lag, iact = quadprog.solve_qp(H, -g)
        case["quadprog"] = {
            "x": x.tolist(),
            "objective": float(f),
            "multipliers": lag.tolist(),
            "active": sorted(int(i) - 1 for i in iact if i > 0),
        }
    except ValueError as e:
        # quadprog also says this of some feasible but degenerate problems (many constraints
        # through one point): those are checked against the brute-force enumeration instead.
        assert "constraints are inconsistent" in str(e), e
        case["quadprog"] = None
    out.append(case)


for k in range(120):
    n = int(rng.integers(1, 11))
    m = int(rng.integers(0, 31))
    A = rng.standard_normal((n, n))
    cond = 10.0 ** rng.uniform(0, 6) if k % 3 == 0 else 1.0
    U, _, Vt = np.linalg.svd(A)
    s = np.geomspace(1.0, 1.0 / cond, n)
    H = (U * s) @ U.T
    H = 0.5 * (H + H.T)
    g = rng.standard_normal(n) * 3
    C = rng.standard_normal((m, n))
    xf = rng.standard_normal(n)
    slack = np.abs(rng.standard_normal(m)) * (rng.uniform(size=m) < 0.7)
    d = C @ xf - slack
    add(f"random_{k}", H, g, C, d)

# Degenerate: repeated constraints, parallel ones, and constraints through one point.
for k in range(20):
    n = int(rng.integers(2, 7))
    A = rng.standard_normal((n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    g = rng.standard_normal(n) * 5
    C = rng.standard_normal((4, n))
    C = np.vstack([C, C[:2], 2.0 * C[:1], rng.standard_normal((3, n))])
    xf = np.zeros(n)
    d = C @ xf  # every constraint passes through 0: many are active together
    d[len(d) - 3 :] -= 0.5
    add(f"degenerate_{k}", H, g, C, d)

# Friction-pyramid-like: a "foot" wrench in a box, the objective pulls outside.
for k in range(10):
    n = 6
    A = rng.standard_normal((n, n))
    H = A @ A.T + 1e-3 * np.eye(n)
    g = rng.standard_normal(n) * 50
    C = np.vstack([np.eye(n), -np.eye(n)])
    d = -np.ones(2 * n) * rng.uniform(0.5, 2.0)
    add(f"box_{k}", H, g, C, d)

# Infeasible.
for k in range(10):
    n = int(rng.integers(1, 8))
    A = rng.standard_normal((n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    g = rng.standard_normal(n)
    a = rng.standard_normal(n)
    C = np.vstack([a, -a, rng.standard_normal((3, n))])
    d = np.array([1.0, 0.0] + [-10.0] * 3)
    add(f"infeasible_{k}", H, g, C, d, feasible=False)

path = pathlib.Path(__file__).resolve().parents[2] / "service/tests/fixtures/qp_quadprog.json"
path.parent.mkdir(parents=True, exist_ok=True)
meta = {"generator": "scripts/qp/make_fixtures.py", "quadprog": "0.1.14", "numpy": np.__version__}
path.write_text(json.dumps({"meta": meta, "cases": out}, indent=None) + "\n")
solved = sum(c["quadprog"] is not None for c in out)
print(f"{len(out)} cases, {sum(c['feasible'] for c in out)} feasible, {solved} solved by quadprog -> {path}")
