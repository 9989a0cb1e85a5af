#!/usr/bin/env python3
"""Tests of tools/bench_track.py on the probe benchmark (tests/bench_track/probe.cpp), a few seconds in all:
it names a benchmark that was deliberately slowed (DUET_BENCH_PROBE_SLOW=1 triples its work) and only that
one, passes two unchanged runs, records the run's context, and rejects bad input with exit 2 naming the file,
the field and the value."""
import argparse
import json
import os
import shutil
import subprocess
import sys

FAILURES = []


def check(cond, what, detail=""):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)
        if detail:
            print("     " + detail.replace("\n", "\n     "))


def track(script, *args, env=None):
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run([sys.executable, script, *args], capture_output=True, text=True, env=e)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--script", required=True)
    ap.add_argument("--probe", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    hist = os.path.join(a.work, "history")

    def run(out, slow=False):
        # 9 repetitions (compare.py's U test wants at least 9) of about 20 ms each per benchmark.
        r = track(a.script, "run", "--binary", a.probe, "--repetitions", "9", "--min-time", "0.02", "--out", out,
                  "--quiet", env={"DUET_BENCH_PROBE_SLOW": "1" if slow else "0"})
        check(r.returncode == 0, "run writes %s" % os.path.basename(out), r.stderr[-2000:])
        return r

    base, same, slow = (os.path.join(hist, n) for n in ("base.json", "same.json", "slow.json"))
    run(base)
    run(same)
    run(slow, slow=True)

    with open(base, encoding="utf-8") as f:
        data = json.load(f)
    ctx = data["context"]
    check(len(ctx.get("duet_commit", "")) >= 7, "the context records the commit", json.dumps(ctx))
    check(ctx.get("duet_dirty") in ("true", "false"), "the context records whether the work tree was dirty")
    check("core" in ctx.get("duet_machine", ""), "the context records the machine", ctx.get("duet_machine", ""))
    check("duet_recorded" in ctx and "host_name" in ctx, "the context has the date and the library's host fields")
    iters = [b for b in data["benchmarks"] if b.get("run_type") == "iteration"]
    check(len(iters) == 18, "9 repetitions of each of the 2 probe benchmarks", str(len(iters)))

    r = track(a.script, "compare", base, same, "--threshold", "0.25")
    check(r.returncode == 0, "two unchanged runs pass (exit 0)", r.stdout + r.stderr)
    check("no benchmark got slower" in r.stdout, "and say so", r.stdout)

    r = track(a.script, "compare", base, slow, "--threshold", "0.25")
    check(r.returncode == 1, "a slowed benchmark fails the comparison (exit 1)", r.stdout + r.stderr)
    slower = [ln for ln in r.stdout.splitlines() if ln.startswith("SLOWER: ")]
    check(len(slower) == 1 and slower[0].startswith("SLOWER: BM_ProbeSlowed:"), "it names the slowed benchmark and only it",
          r.stdout)
    check("U test p =" in r.stdout and "BM_ProbeSlowed" in r.stdout, "with its p-value", r.stdout)
    check("Time Old" in r.stdout or "CPU Old" in r.stdout, "and compare.py's own table is shown", r.stdout[:500])

    # The reverse direction is faster, not slower.
    r = track(a.script, "compare", slow, base, "--threshold", "0.25")
    check(r.returncode == 0 and "faster: BM_ProbeSlowed" in r.stdout, "a speed-up is reported but passes", r.stdout)

    # Without arguments: the two newest files of the history (same, then slow: mtime order).
    os.utime(base, (1, 1))
    os.utime(same, (2, 2))
    r = track(a.script, "compare", "--history", hist, "--threshold", "0.25")
    check(r.returncode == 1 and "same.json -> slow.json" in r.stdout, "the default compares the two newest history files",
          r.stdout + r.stderr)

    # A default history file name: <date>_<short sha>[-dirty].json.
    r = track(a.script, "run", "--binary", a.probe, "--repetitions", "2", "--min-time", "0.001", "--history", hist,
              "--commit", "0123456789abcdef", "--quiet", "--", "--benchmark_filter=BM_ProbeSteady")
    name = os.path.basename(r.stdout.strip())
    check(r.returncode == 0 and name.endswith("_0123456789.json") and len(name) == len("YYYY-MM-DD_0123456789.json"),
          "run names the history file by date and short sha", name + r.stderr[-500:])

    # Bad input: exit 2 naming the file, the field and the value.
    bad = os.path.join(a.work, "bad.json")
    cases = [
        ("{\"context\": {}, \"benchmarks\": []}", ["bad.json", "benchmarks", "missing or empty"]),
        ("{\"benchmarks\": [{\"name\": \"x\", \"real_time\": 1, \"cpu_time\": 1}]}", ["bad.json", "context"]),
        ("{\"context\": {}, \"benchmarks\": [{\"name\": \"x\", \"real_time\": \"fast\", \"cpu_time\": 1}]}",
         ["bad.json", "benchmarks[0].real_time", "expected a number", "'fast'"]),
        ("{\"context\": {}, \"benchmarks\": [{\"real_time\": 1, \"cpu_time\": 1}]}", ["benchmarks[0].name"]),
        ("[1, 2]", ["bad.json", "expected a Google Benchmark JSON object"]),
        ("{\"context\": ", ["bad.json", "invalid JSON"]),
    ]
    for text, needles in cases:
        with open(bad, "w", encoding="utf-8") as f:
            f.write(text)
        r = track(a.script, "compare", base, bad)
        check(r.returncode == 2 and all(n in r.stderr for n in needles), "bad run file %s: exit 2 naming %s" % (text[:30], needles),
              r.stderr)
    r = track(a.script, "compare", base, os.path.join(a.work, "missing.json"))
    check(r.returncode == 2 and "missing.json" in r.stderr, "a missing run: exit 2 naming it", r.stderr)
    r = track(a.script, "compare", base, same, "--alpha", "2")
    check(r.returncode == 2 and "--alpha" in r.stderr and "'2'" in r.stderr, "a bad alpha: exit 2 naming it", r.stderr)
    r = track(a.script, "run", "--binary", os.path.join(a.work, "nothing"), "--out", bad)
    check(r.returncode == 2 and "--binary" in r.stderr and "nothing" in r.stderr, "a missing binary: exit 2 naming it", r.stderr)
    r = track(a.script, "run", "--binary", a.probe, "--repetitions", "1", "--out", bad)
    check(r.returncode == 2 and "--repetitions" in r.stderr, "one repetition: exit 2 (no U test)", r.stderr)

    print("%d failure(s)" % len(FAILURES))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
