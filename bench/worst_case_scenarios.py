#!/usr/bin/env python3
"""Scenarios at the documented limits, for the cost of their validation (docs/reliability.md,
section 7). All in a 1000 x 1000 x 3 m arena; deterministic (seed 21).
  python3 bench/worst_case_scenarios.py KIND ARGS > file.json
  time coopnav-inspect validate file.json
KIND:
  obstacles N       N static obstacles (boxes, walls, cylinders, 1-10 m), 2 agents, 1 pair
  agents A P        A agents x P pairs, no obstacles
  full A P N M      A agents x P pairs, N static obstacles and M moving boxes between them
  bigboxes N        N boxes of 989 x 989 m on top of each other, a free strip along one edge
  diagonal N        N walls across the arena at 45 degrees, 0.05 m thick
  sweepgap          64 x 256 starts and goals inside the bounding box of 4096 diagonal sweeps
  sweepedge M       64 x 256 starts and goals 0.36 m outside the edge of M identical diagonal
                    sweeps (each needs the exact distance to each sweep: refused as too large
                    to validate for M = 4096)
"""
import json, random, sys, math
rng = random.Random(21)
L = 1000.0
def base(name):
    return {"name": name, "type": "dynamic", "bounds": {"min": [0, 0, 0], "max": [L, L, 3]}}
def pairs_grid(A, P):
    # starts in the strip x in [5, 251], goals in [749, 995]; pairs p and p + 64 share a column,
    # offset in y, so every start and goal is distinct and the middle of the arena stays free
    pairs = []
    for p in range(P):
        sx = 5 + 3.9 * (p % 64); gx = L - 5 - 3.9 * (p % 64); dy = 3.5 * (p // 64)
        ys = [5 + a * 15.5 + dy for a in range(A)]
        pairs.append({"starts": [[round(sx, 2), round(y, 2)] for y in ys], "goals": [[round(gx, 2), round(y + 0.5, 2)] for y in ys]})
    return pairs
def points(pairs):
    return [tuple(q) for p in pairs for k in ("starts", "goals") for q in p[k]]
_buckets = {}
def far(x, y, pts, d):
    # pts is bucketed once (by identity) in 20 m squares; d <= 20
    key = id(pts)
    if key not in _buckets:
        b = {}
        for a, c in pts: b.setdefault((int(a // 20), int(c // 20)), []).append((a, c))
        _buckets[key] = b
    b = _buckets[key]; i, j = int(x // 20), int(y // 20)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for a, c in b.get((i + di, j + dj), ()):
                if (x - a) ** 2 + (y - c) ** 2 <= d * d: return False
    return True
def statics(N, pts, d=4.0):
    obs = []
    while len(obs) < N:
        x, y = rng.uniform(5, L - 5), rng.uniform(5, L - 5)
        if not far(x, y, pts, d + 6): continue
        k = len(obs) % 3
        if k == 0: obs.append({"box": {"center": [round(x, 2), round(y, 2), 1.5], "size": [round(rng.uniform(1, 3), 2), round(rng.uniform(1, 3), 2), 3], "yaw": round(rng.uniform(-3, 3), 3)}})
        elif k == 1:
            a = rng.uniform(0, math.pi); l = rng.uniform(2, 10) / 2
            obs.append({"wall": {"from": [round(x - l * math.cos(a), 2), round(y - l * math.sin(a), 2)], "to": [round(x + l * math.cos(a), 2), round(y + l * math.sin(a), 2)]}})
        else: obs.append({"cylinder": {"center": [round(x, 2), round(y, 2)], "radius": round(rng.uniform(0.5, 1.5), 2)}})
    return obs
def movers(M, pts):
    out = []
    while len(out) < M:
        x, y = rng.uniform(5, L - 5), rng.uniform(5, L - 5)
        if not far(x, y, pts, 12): continue
        out.append({"size": [1, 1, 3], "from": [round(x, 2), round(y - 2, 2), 1.5], "to": [round(x, 2), round(y + 2, 2), 1.5], "speed": 1.5})
    return out
kind = sys.argv[1]
if kind == "obstacles":
    d = base("wc_obstacles"); d["pairs"] = [{"starts": [[2, 500], [2, 510]], "goals": [[998, 500], [998, 510]]}]
    d["obstacles"] = statics(int(sys.argv[2]), points(d["pairs"]))
elif kind == "agents":
    d = base("wc_agents"); d["pairs"] = pairs_grid(int(sys.argv[2]), int(sys.argv[3]))
elif kind == "full":
    A, P, N, M = map(int, sys.argv[2:6])
    d = base("wc_full"); d["pairs"] = pairs_grid(A, P); pts = points(d["pairs"])
    d["obstacles"] = statics(N, pts); d["moving_obstacles"] = movers(M, pts)
elif kind == "bigboxes":
    N = int(sys.argv[2]); d = base("wc_bigboxes")
    d["pairs"] = [{"starts": [[2, 2], [5, 2]], "goals": [[995, 2], [998, 2]]}]
    # all boxes cover y in [6, 996] (full height), x in [5, 995]: the strip y < 6 stays free
    d["obstacles"] = [{"box": {"center": [500 + rng.uniform(-0.5, 0.5), 501 + rng.uniform(-0.5, 0.5), 1.5], "size": [989, 989, 3]}} for _ in range(N)]
elif kind == "diagonal":
    N = int(sys.argv[2]); d = base("wc_diagonal")
    d["pairs"] = [{"starts": [[2, 998], [2, 990]], "goals": [[10, 998], [2, 982]]}]
    obs = []
    for i in range(N):
        off = -950 + 1900.0 * i / max(1, N - 1)   # line y = x + off, clipped to the arena
        x0, x1 = max(0.0, -off) + 1, min(L, L - off) - 1
        if x1 - x0 < 1: continue
        obs.append({"wall": {"from": [round(x0, 3), round(x0 + off, 3)], "to": [round(x1, 3), round(x1 + off, 3)], "thickness": 0.05}})
    d["obstacles"] = obs
if kind not in ("sweepgap", "sweepedge"): print(json.dumps(d))
if kind == "sweepgap":
    # every start and goal inside the box around each of 4096 diagonal sweeps, outside the sweeps
    d = base("wc_sweepgap")
    d["pairs"] = [{"starts": [[round(100 + 1.1 * p, 2), 500 + 6 * a] for a in range(64)],
                   "goals": [[500 + 6 * a, round(100 + 1.1 * p, 2)] for a in range(64)]} for p in range(256)]
    d["moving_obstacles"] = [{"size": [40, 40, 3], "from": [100 + rng.uniform(-1, 1), 100 + rng.uniform(-1, 1), 1.5],
                              "to": [900 + rng.uniform(-1, 1), 900 + rng.uniform(-1, 1), 1.5]} for _ in range(4096)]
    print(json.dumps(d))
if kind == "sweepedge":
    # 4096 identical diagonal sweeps; every start and goal 0.36 m outside a slanted edge, inside
    # the sweep of the box grown by the radius: every point needs the exact distance to every sweep
    d = base("wc_sweepedge")
    pairs = []
    for p in range(256):
        xs = [150 + 10 * a + 0.03 * p for a in range(64)]
        pairs.append({"starts": [[round(x, 4), round(x + 40.509, 4)] for x in xs], "goals": [[round(x, 4), round(x - 40.509, 4)] for x in xs]})
    d["pairs"] = pairs
    d["moving_obstacles"] = [{"size": [40, 40, 3], "from": [100, 100, 1.5], "to": [900, 900, 1.5]} for _ in range(int(sys.argv[2]))]
    print(json.dumps(d))
