#!/usr/bin/env python3
"""benches/rounds_tables.py DIR: the tables of a sitting in rounds (benches/rounds.sh): per id the min (and max) of the
rounds' criterion medians; the peers' min (and max) over their runs; ratios best against best."""
import json, sys, os, glob, re, collections
d = sys.argv[1]
def bencher(pattern):
    out = collections.defaultdict(list)
    for f in sorted(glob.glob(os.path.join(d, pattern))):
        for line in open(f):
            m = re.match(r"test (\S+) \.\.\. bench:\s+([\d,]+) ns/iter", line)
            if m: out[m.group(1)].append(float(m.group(2).replace(",", "")))
    return out
nat, de = bencher("native-kd-*.txt"), bencher("default-kd-*.txt")
nb, db = bencher("native-batch-*.txt"), bencher("default-batch-*.txt")
peers = [json.load(open(f)) for f in sorted(glob.glob(os.path.join(d, "peers-*.json")))]
nrounds = len(glob.glob(os.path.join(d, "native-kd-*.txt")))
print(f"{nrounds} rounds, {len(peers)} peer runs")
fns = ["rnea", "mass_matrix", "aba", "mass_matrix_inverse", "rnea_derivatives", "aba_derivatives"]
pk = {"rnea": "rnea", "mass_matrix": "crba", "aba": "aba", "mass_matrix_inverse": "minverse",
      "rnea_derivatives": "rnea_derivatives", "aba_derivatives": "aba_derivatives"}
nan = float("nan")
def mn(t, k): v = t.get(k); return min(v) if v else nan
def mx(t, k): v = t.get(k); return max(v) if v else nan
def pv(robot, f, sec="pinocchio_codegen", suf="_direct_ns"):
    return [p[sec][robot][pk[f] + suf] for p in peers if robot in p.get(sec, {})]
for robot in ["baxter_right", "panda", "ur5"]:
    print(f"\n| {robot} | generated, native | generic, native | generated, default | generic, default | Pinocchio codegen, direct | codegen / generated |")
    print("|---|---|---|---|---|---|---|")
    for f in fns:
        k1, k2 = f"{f}/{robot}/generated", f"{f}/{robot}/generic"
        p = pv(robot, f)
        gn = mn(nat, k1)
        warn = ""
        if mn(de, k1) >= mn(de, k2) or gn >= mn(nat, k2): warn = " (!)"
        print(f"| {f} | {gn:.0f} ({mx(nat,k1):.0f}) | {mn(nat,k2):.0f} ({mx(nat,k2):.0f}) | {mn(de,k1):.0f} ({mx(de,k1):.0f}) | {mn(de,k2):.0f} ({mx(de,k2):.0f}) | {min(p):.0f} ({max(p):.0f}) | {min(p)/gn:.2f}{warn} |")
    k1, k2 = f"control_tick/{robot}/generated/coupled", f"control_tick/{robot}/generic/coupled"
    print(f"| control tick, coupled | {mn(nat,k1):.0f} ({mx(nat,k1):.0f}) | {mn(nat,k2):.0f} ({mx(nat,k2):.0f}) | {mn(de,k1):.0f} ({mx(de,k1):.0f}) | {mn(de,k2):.0f} ({mx(de,k2):.0f}) | | generic / generated {mn(nat,k2)/mn(nat,k1):.2f} ({mn(de,k2)/mn(de,k1):.2f}) |")
print("\nbatch baxter_right, ns per state over 1024 states, min of the rounds (max):")
print("| function | single | t1 | t2 | t1 ratio | t2 ratio | generic t1 | generic t2 | default t1 | default t2 |")
print("|---|---|---|---|---|---|---|---|---|---|")
N = 1024
for f in ["fk", "kinematics", "rnea", "mass_matrix", "aba", "rnea_derivatives", "aba_derivatives"]:
    s = mn(nat, f"{f}/baxter_right/generated")
    b = lambda t, k: (mn(t, k) / N, mx(t, k) / N)
    t1, t2 = b(nb, f"batch/{f}/baxter_right/generated/t1"), b(nb, f"batch/{f}/baxter_right/generated/t2")
    c1, c2 = b(nb, f"batch/{f}/baxter_right/generic/t1"), b(nb, f"batch/{f}/baxter_right/generic/t2")
    d1, d2 = b(db, f"batch/{f}/baxter_right/generated/t1"), b(db, f"batch/{f}/baxter_right/generated/t2")
    fm = lambda x: f"{x[0]:.0f} ({x[1]:.0f})"
    print(f"| {f} | {s:.0f} | {fm(t1)} | {fm(t2)} | {s/t1[0]:.1f}x | {s/t2[0]:.1f}x | {fm(c1)} | {fm(c2)} | {fm(d1)} | {fm(d2)} |")
for key in ["rnea_parallel_t1_ns_per_state", "rnea_parallel_t2_ns_per_state", "aba_parallel_t1_ns_per_state", "aba_parallel_t2_ns_per_state", "rnea_python_loop_ns_per_state"]:
    v = [p["pinocchio_batch"]["baxter_right"][key] for p in peers if "pinocchio_batch" in p]
    print(f"{key}: min {min(v):.0f} max {max(v):.0f} runs {[round(x) for x in v]}")
for r in ["baxter_right", "panda", "ur5"]:
    print(r, "pinocchio (plain) rnea min", round(min(p["pinocchio"][r]["rnea_ns"] for p in peers)))
