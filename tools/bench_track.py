#!/usr/bin/env python3
"""Performance tracking for duet's microbenchmarks (docs/results.md, "Performance tracking").

  tools/bench_track.py run [--binary B] [--filter RE] [--repetitions N] [--min-time S]
                           [--history DIR | --out FILE] [-- extra benchmark flags]
  tools/bench_track.py compare [BASE [NEW]] [--history DIR] [--alpha A] [--threshold T] [--metric cpu|real]

`run` runs the Google Benchmark binary with JSON output and repetitions, records the commit, the build and
the machine in the file's context, and writes benchmarks/history/<date>_<short sha>[-dirty].json.
`compare` runs Google Benchmark's compare.py (Debian's libbenchmark-tools) on two such files, takes the
Mann-Whitney U test p-value it computes over the repetitions, and names every benchmark that got slower
beyond its noise: p < alpha *and* a median slowdown above the threshold. BASE and NEW are files or short
shas (matched in the history); without them, the two newest history files.

Exit codes: 0 nothing got slower, 1 some benchmark got slower (named on stdout), 2 bad input (a missing or
malformed file, a missing tool), each naming the file, the field and the value. Standard library only; the
comparison itself needs compare.py and its scipy.
"""
import argparse
import datetime
import glob
import json
import os
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_HISTORY = os.path.join(ROOT, "benchmarks", "history")
DEFAULT_BINARY = os.path.join(ROOT, "build", "benchmarks", "duet_benchmarks")
# Where Debian's libbenchmark-tools puts Google Benchmark's comparison tool.
DEFAULT_COMPARE = "/usr/share/benchmark/compare.py"


class BadInput(Exception):
    """Bad input: the message names the file, the field and the value."""


def git(*args):
    try:
        return subprocess.run(["git", "-C", ROOT, *args], check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def machine_name():
    """'<model name> (<N> logical cores)' from /proc/cpuinfo, or 'unknown machine'."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            models = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        if models:
            return "%s (%d logical cores)" % (models[0], len(models))
    except OSError:
        pass
    return "unknown machine"


def build_type(binary):
    """CMAKE_BUILD_TYPE from the CMakeCache.txt of the build directory holding `binary` ('' when not found)."""
    d = os.path.dirname(os.path.abspath(binary))
    for _ in range(4):
        cache = os.path.join(d, "CMakeCache.txt")
        if os.path.exists(cache):
            with open(cache, encoding="utf-8", errors="replace") as f:
                for ln in f:
                    if ln.startswith("CMAKE_BUILD_TYPE:"):
                        return ln.split("=", 1)[1].strip()
            return ""
        d = os.path.dirname(d)
    return ""


def cmd_run(args):
    binary = args.binary
    if not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        raise BadInput("--binary: not an executable file (value '%s'); build it with "
                       "cmake --build build --target duet_benchmarks" % binary)
    if args.repetitions < 2:
        raise BadInput("--repetitions: the U test needs at least 2 repetitions, 9 or more to be meaningful "
                       "(value '%d')" % args.repetitions)
    sha = args.commit or git("rev-parse", "HEAD") or "unknown"
    dirty = bool(git("status", "--porcelain", "--untracked-files=no")) if not args.commit else False
    stamp = datetime.datetime.now().astimezone()
    if args.out:
        out = args.out
    else:
        name = "%s_%s%s.json" % (stamp.strftime("%Y-%m-%d"), sha[:10], "-dirty" if dirty else "")
        out = os.path.join(args.history, name)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    context = {
        "duet_commit": sha,
        "duet_dirty": "true" if dirty else "false",
        "duet_machine": machine_name(),
        "duet_build_type": build_type(binary),
        "duet_recorded": stamp.isoformat(timespec="seconds"),
    }
    cmd = [binary, "--benchmark_out=" + out, "--benchmark_out_format=json",
           "--benchmark_repetitions=%d" % args.repetitions, "--benchmark_report_aggregates_only=false"]
    if args.filter:
        cmd.append("--benchmark_filter=" + args.filter)
    if args.min_time is not None:
        cmd.append("--benchmark_min_time=%g" % args.min_time)
    # One flag: the library keeps the last --benchmark_context; pairs are split at ',' and '='.
    cmd.append("--benchmark_context=" + ",".join(
        "%s=%s" % (k, re.sub(r"[,=]", ";", v)) for k, v in context.items()))
    cmd += args.extra
    print("bench_track: " + " ".join(cmd), file=sys.stderr)
    rc = subprocess.run(cmd, stdout=sys.stderr if args.quiet else None).returncode
    if rc != 0:
        raise BadInput("%s: the benchmark binary exited with %d" % (binary, rc))
    load_run(out)  # the file it wrote must be a benchmark run
    print(out)
    return 0


def load_run(path):
    """The JSON of a benchmark run, checked: a 'context' object and a non-empty 'benchmarks' array."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise BadInput("%s: cannot read the file (%s)" % (path, e.strerror))
    except json.JSONDecodeError as e:
        raise BadInput("%s: invalid JSON: %s (line %d)" % (path, e.msg, e.lineno))
    if not isinstance(data, dict):
        raise BadInput("%s: expected a Google Benchmark JSON object (value '%s')" % (path, str(data)[:40]))
    if not isinstance(data.get("context"), dict):
        raise BadInput("%s: context: missing or not an object (value '%s')" % (path, str(data.get("context"))[:40]))
    bms = data.get("benchmarks")
    if not isinstance(bms, list) or not bms:
        raise BadInput("%s: benchmarks: missing or empty (value '%s')" % (path, str(bms)[:40]))
    for i, b in enumerate(bms):
        if not isinstance(b, dict) or not isinstance(b.get("name"), str):
            raise BadInput("%s: benchmarks[%d].name: missing or not a string (value '%s')" % (path, i, str(b)[:60]))
        for key in ("real_time", "cpu_time"):
            if not isinstance(b.get(key), (int, float)) or isinstance(b.get(key), bool):
                raise BadInput("%s: benchmarks[%d].%s: expected a number (value '%s')" % (path, i, key, b.get(key)))
    return data


def repetitions(data, metric):
    """run_name -> (the metric of each repetition, time unit), from the iteration entries."""
    out = {}
    for b in data["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        name = b.get("run_name", b["name"])
        out.setdefault(name, ([], b.get("time_unit", "ns")))[0].append(float(b[metric]))
    return out


def resolve(ref, history):
    """A file, or the newest history file whose name holds `ref` (a short sha)."""
    if os.path.isfile(ref):
        return ref
    hits = sorted(f for f in glob.glob(os.path.join(history, "*.json")) if ref in os.path.basename(f))
    if not hits:
        raise BadInput("%s: no such file, and no history file in %s names it" % (ref, history))
    return max(hits, key=os.path.getmtime)


def find_python_with_scipy():
    """An interpreter that can run compare.py (it imports scipy): $DUET_BENCH_PYTHON, Debian's python3, ours."""
    candidates = [os.environ.get("DUET_BENCH_PYTHON"), "/usr/bin/python3", sys.executable]
    for py in [c for c in candidates if c]:
        try:
            if subprocess.run([py, "-c", "import scipy.stats, numpy"], capture_output=True).returncode == 0:
                return py
        except OSError:
            continue
    raise BadInput("compare.py: no python3 with scipy found (Debian: python3-scipy, installed by tools/setup.sh; "
                   "or set DUET_BENCH_PYTHON)")


def cmd_compare(args):
    refs = args.runs
    if len(refs) > 2:
        raise BadInput("compare: at most two runs (BASE NEW), got %d (value '%s')" % (len(refs), " ".join(refs)))
    if len(refs) < 2:
        files = sorted(glob.glob(os.path.join(args.history, "*.json")), key=os.path.getmtime)
        if len(files) < 2 - len(refs):
            raise BadInput("%s: compare needs two runs and the history holds %d" % (args.history, len(files)))
        refs = ([refs[0]] if refs else [files[-2]]) + [files[-1]]
    base, new = (resolve(r, args.history) for r in refs)
    if not (0.0 < args.alpha < 1.0):
        raise BadInput("--alpha: must be in (0, 1) (value '%g')" % args.alpha)
    if args.threshold < 0.0:
        raise BadInput("--threshold: must be >= 0 (value '%g')" % args.threshold)
    run_base, run_new = load_run(base), load_run(new)
    for field in ("duet_machine", "host_name", "num_cpus"):
        a, b = run_base["context"].get(field), run_new["context"].get(field)
        if a is not None and b is not None and a != b:
            print("bench_track: warning: context.%s differs ('%s' vs '%s'): timings of two machines" % (field, a, b),
                  file=sys.stderr)

    compare = os.environ.get("DUET_BENCH_COMPARE", DEFAULT_COMPARE)
    if not os.path.isfile(compare):
        raise BadInput("%s: compare.py not found (Debian: libbenchmark-tools, installed by tools/setup.sh; or set "
                       "DUET_BENCH_COMPARE)" % compare)
    python = find_python_with_scipy()
    dump = new + ".compare.json" if args.keep_dump else os.path.join(
        os.path.dirname(os.path.abspath(new)), ".bench_track_%d.json" % os.getpid())
    proc = subprocess.run([python, compare, "--no-color", "--display_aggregates_only", "--alpha", str(args.alpha), "-d", dump, "benchmarks",
                           base, new], capture_output=True, text=True)
    if proc.returncode != 0:
        raise BadInput("%s: failed with %d: %s" % (compare, proc.returncode, proc.stderr.strip()[-400:]))
    if not args.quiet:
        print(proc.stdout, end="")
    try:
        with open(dump, encoding="utf-8") as f:
            report = json.load(f)
    finally:
        if not args.keep_dump and os.path.exists(dump):
            os.remove(dump)

    pkey = "cpu_pvalue" if args.metric == "cpu" else "time_pvalue"
    metric = "cpu_time" if args.metric == "cpu" else "real_time"
    reps_base, reps_new = repetitions(run_base, metric), repetitions(run_new, metric)
    slower, faster, untested = [], [], []
    for entry in report:
        name = entry.get("name")
        utest = entry.get("utest") or {}
        if name not in reps_base or name not in reps_new:
            continue
        old_median = statistics.median(reps_base[name][0])
        new_median = statistics.median(reps_new[name][0])
        change = new_median / old_median - 1.0 if old_median > 0 else 0.0
        if pkey not in utest:
            untested.append(name)
            continue
        p = utest[pkey]
        line = "%s: %s median %.4g -> %.4g %s (%+.1f %%), U test p = %.3g over %d vs %d repetitions" % (
            name, args.metric, old_median, new_median, reps_base[name][1], 100.0 * change, p,
            utest.get("nr_of_repetitions", 0), utest.get("nr_of_repetitions_other", 0))
        if p < args.alpha and change > args.threshold:
            slower.append(line)
        elif p < args.alpha and change < -args.threshold:
            faster.append(line)
    only_base = sorted(set(reps_base) - set(reps_new))
    only_new = sorted(set(reps_new) - set(reps_base))
    print("bench_track: %s -> %s (alpha %g, threshold %+.1f %%, %s time)" % (
        os.path.basename(base), os.path.basename(new), args.alpha, 100.0 * args.threshold, args.metric))
    for ln in faster:
        print("faster: " + ln)
    for name in untested:
        print("untested: %s (fewer than 2 repetitions in one of the runs: no U test)" % name)
    if only_base or only_new:
        print("not compared: only in the base: %s; only in the new run: %s" % (
            ", ".join(only_base) or "none", ", ".join(only_new) or "none"))
    for ln in slower:
        print("SLOWER: " + ln)
    if slower:
        print("bench_track: %d benchmark(s) got slower beyond their noise" % len(slower))
        return 1
    print("bench_track: no benchmark got slower beyond its noise")
    return 0


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the benchmarks into a history file")
    r.add_argument("--binary", default=DEFAULT_BINARY, help="Google Benchmark binary (default build/benchmarks/duet_benchmarks)")
    r.add_argument("--filter", default="", help="--benchmark_filter regular expression (default: all)")
    r.add_argument("--repetitions", type=int, default=9, help="repetitions per benchmark (default 9, the U test's minimum for a meaningful p)")
    r.add_argument("--min-time", type=float, default=None, help="--benchmark_min_time in s per repetition")
    r.add_argument("--history", default=DEFAULT_HISTORY, help="history directory (default benchmarks/history)")
    r.add_argument("--out", default="", help="write this file instead of a history file")
    r.add_argument("--commit", default="", help="record this commit instead of the work tree's HEAD")
    r.add_argument("--quiet", action="store_true", help="the binary's console table to stderr")
    r.add_argument("extra", nargs="*", help="further flags for the binary (after --)")
    c = sub.add_parser("compare", help="compare two runs with compare.py's U test")
    c.add_argument("runs", nargs="*", help="BASE NEW: files or short shas in the history (default: the two newest)")
    c.add_argument("--history", default=DEFAULT_HISTORY, help="history directory (default benchmarks/history)")
    c.add_argument("--alpha", type=float, default=0.05, help="U test significance level (default 0.05)")
    c.add_argument("--threshold", type=float, default=0.05, help="median slowdown that counts, relative (default 0.05)")
    c.add_argument("--metric", choices=["cpu", "real"], default="cpu", help="CPU time (default) or wall time")
    c.add_argument("--keep-dump", action="store_true", help="keep compare.py's JSON next to NEW (NEW.compare.json)")
    c.add_argument("--quiet", action="store_true", help="omit compare.py's table")
    args = parser.parse_args(argv)
    try:
        return cmd_run(args) if args.command == "run" else cmd_compare(args)
    except BadInput as e:
        print("bench_track: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
