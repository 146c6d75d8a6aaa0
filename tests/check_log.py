#!/usr/bin/env python3
"""The run's log (README, "Running a case"): the flow step is reported only when it has changed by more
than a factor 1.5 since it was last reported, the summary at the end gives the range of the flow steps and
what limited them, and --quiet leaves only that summary.

Runs the hot jet of tests/data/restart_jet.yaml with dt_max raised so that the advective limit moves the
step, with a progress line after every step (so every step's dt is in the log).
Usage: check_log.py MPIEXEC CFDDEM CASE.yaml"""
import os, re, subprocess, sys
import launch  # tests/launch.py: the MPI launcher CMake found

mpiexec, exe, base = sys.argv[1:4]
text = open(base).read()
text = text.replace("dt_max: 1.0e-4", "dt_max: 1.0e-3").replace("progress_seconds: 1e9", "progress_seconds: 0")
text = re.sub(r"directory: \S+", "directory: out/log", text)
assert "dt_max: 1.0e-3" in text and "progress_seconds: 0" in text, "the base case changed: update this test"
with open("log.yaml", "w") as f:
    f.write(text)


def run(*extra):
    r = subprocess.run(launch.mpirun(2, mpiexec) + [exe, *extra, "log.yaml"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout.splitlines()


lines = run()
print("\n".join(lines))
reported = [float(m.group(1)) for m in (re.match(r"  dt = (\S+) s \((\S+) limit\) from step", l) for l in lines) if m]
steps = [float(m.group(1)) for m in (re.match(r"t = \S+ s  step \d+  dt = (\S+) s", l) for l in lines) if m]
assert len(steps) > 20, "expected a progress line per step"
assert reported, "no time-step line"
for a, b in zip(reported, reported[1:]):
    assert b > 1.5 * a or b * 1.5 < a, f"reported {a:.4e} then {b:.4e} s: less than a factor 1.5 apart"
# the step did move (else this test shows nothing): by more than the factor, and also by less
assert max(steps) > 1.5 * min(steps), (min(steps), max(steps))
small_moves = sum(1 for a, b in zip(steps, steps[1:]) if a != b and max(a, b) < 1.5 * min(a, b))
assert small_moves > 5, "the step hardly changed: the test needs a case whose step moves"
assert len(reported) < 0.2 * small_moves, (len(reported), small_moves)
summary = [l for l in lines if l.startswith("  flow steps: ")]
assert len(summary) == 1, summary
m = re.match(r"  flow steps: dt (\S+) to (\S+) s; limit (.*?); DEM sub-steps (\d+) to (\d+)", summary[0])
assert m, summary[0]
lo, hi = float(m.group(1)), float(m.group(2))
assert abs(hi - max(steps)) <= 1e-3 * hi, (hi, max(steps))  # the steps shortened for outputs are shorter
assert min(steps) * (1 - 1e-3) <= lo <= hi, (lo, min(steps))
shares = [float(p) for p in re.findall(r"(\d+) %", m.group(3))]
assert "advective" in m.group(3) and abs(sum(shares) - 100) <= len(shares), m.group(3)

quiet = run("--quiet")
print("\n".join(quiet))
assert quiet and quiet[0].startswith("done: "), quiet[:3]
assert all(l.startswith("done: ") or l.startswith("  ") for l in quiet), quiet
assert not any(l.startswith("  dt = ") or l.startswith("t = ") or l.startswith("cfddem ") for l in quiet), quiet
assert [l for l in quiet if l.startswith("  flow steps: ")] == summary, "--quiet changed the run"
print("check_log: passed")
