#!/usr/bin/env python3
"""check_repartitioned.py OUTDIR: passes when OUTDIR/balance.csv records at least one repartition.

The verification runs on the METIS partition use it to show that their particles did cross partitions
(a run that never repartitioned would test the first partition only)."""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1] + "/balance.csv")))
n = sum(int(r["repartitioned"]) for r in rows)
worst = max(float(r["max_over_mean_work"]) for r in rows)
print(f"{len(rows)} balance checks, {n} repartitions, work over mean at most {worst:.3f}")
sys.exit(0 if n > 0 else 1)
