#!/usr/bin/env python3
"""Criterion medians as TSV: one line `id<TAB>median ns` per benchmark under
target/criterion (or the folder given), from each `new/estimates.json`, sorted by id.
For a group with a throughput (`batch/...`, 1024 states), a third column gives ns per
state. Usage: python3 benches/medians.py [CRITERION_DIR] [ID_PREFIX] > sitting.tsv
"""
import json
import os
import sys

root = sys.argv[1] if len(sys.argv) > 1 else "target/criterion"
prefix = sys.argv[2] if len(sys.argv) > 2 else ""
rows = []
for dirpath, _dirs, files in os.walk(root):
    if os.path.basename(dirpath) != "new" or "estimates.json" not in files:
        continue
    with open(os.path.join(dirpath, "benchmark.json")) as f:
        bench = json.load(f)
    with open(os.path.join(dirpath, "estimates.json")) as f:
        median = json.load(f)["median"]["point_estimate"]
    bid = bench["full_id"]
    if not bid.startswith(prefix):
        continue
    per = ""
    tp = bench.get("throughput") or {}
    if "Elements" in tp:
        per = "\t%.1f" % (median / tp["Elements"])
    rows.append("%s\t%.1f%s" % (bid, median, per))
for r in sorted(rows):
    print(r)
