#!/usr/bin/env python3
"""Queries for tests/net over what the services wrote: the live `softarm watch --json`
stream (one JSON object per metrics snapshot or evaluation report) and the services'
text logs ("[YYYY-mm-dd HH:MM:SS.mmm] [name] [level] message", local time).

  net_check.py counter STREAM SOURCE NAME      latest value of a counter ("" if never seen)
  net_check.py gauge STREAM SOURCE NAME        latest value of a gauge
  net_check.py steps STREAM                    env steps of all worker processes so far
  net_check.py best-success STREAM             highest position success of any report
  net_check.py sources STREAM                  every source seen, one per line
  net_check.py published LEARNER_LOG T         newest weights version the learner had
                                               published at unix time T
  net_check.py acts WORKER_LOG T MIN_VERSION   first time at or after T the worker acts
                                               with a version >= MIN_VERSION
                                               ("version=W latency_s=S", S after T)
  net_check.py batches WORKER_LOG              batches the stopped worker published
  net_check.py goal STREAM T0                  seconds from unix time T0 to the first report
                                               meeting the precision goal (eval::
                                               MeetsPrecisionGoal), with its env steps
  net_check.py reached STREAM T0 RATE          seconds from T0 to the first report with
                                               position success >= RATE
  net_check.py mean STREAM SOURCE GAUGE T0 T1  mean of a gauge over snapshots in [T0, T1],
                                               from the first nonzero one
Exit 0 with the answer on stdout; 1 when the answer does not exist.
"""
import json
import re
import sys
import time

LOG_LINE = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d)\.(\d{3})\] \[[^]]*\] \[[^]]*\] (.*)$")


def stream(path):
    with open(path, errors="replace") as f:
        for line in f:
            line = line.strip()
            if not line.startswith("{"):
                continue
            try:
                yield json.loads(line)
            except ValueError:
                continue  # a line cut by the writer being killed


def latest(path, source, kind, name):
    value = None
    for m in stream(path):
        if m.get("type") == "metrics" and m.get("source") == source and name in m.get(kind, {}):
            value = m[kind][name]
    return value


def steps(path):
    # A restarted worker starts its counter again: add up the peaks of each run of it.
    done, current = {}, {}
    for m in stream(path):
        if m.get("type") != "metrics" or m.get("role") != "worker":
            continue
        s, v = m["source"], m.get("counters", {}).get("env_steps", 0)
        if v < current.get(s, 0):
            done[s] = done.get(s, 0) + current[s]
        current[s] = v
    return sum(done.values()) + sum(current.values())


def log_lines(path):
    with open(path, errors="replace") as f:
        for line in f:
            m = LOG_LINE.match(line.rstrip("\n"))
            if m:
                t = time.mktime(time.strptime(m.group(1), "%Y-%m-%d %H:%M:%S"))
                yield t + int(m.group(2)) / 1000.0, m.group(3)


PUBLISHED = re.compile(r"published weights v(\d+)")
ACTING = re.compile(r"acting with (?:\d+ envs, )?policy v(\d+)")


def published(learner_log, t_at):
    newest = 0
    for t, msg in log_lines(learner_log):
        m = PUBLISHED.search(msg)
        if m and t <= t_at:
            newest = max(newest, int(m.group(1)))
    return newest or None


def acts(worker_log, t_from, min_version):
    for t, msg in log_lines(worker_log):
        m = ACTING.search(msg)
        if m and t >= t_from and int(m.group(1)) >= min_version:
            return "version=%s latency_s=%.2f" % (m.group(1), t - t_from)
    return None


def main(argv):
    cmd = argv[1]
    if cmd in ("counter", "gauge"):
        v = latest(argv[2], argv[3], "counters" if cmd == "counter" else "gauges", argv[4])
        answer = None if v is None else ("%d" % v if cmd == "counter" else "%g" % v)
    elif cmd == "steps":
        answer = "%d" % steps(argv[2])
    elif cmd == "best-success":
        rates = [r["position_success_rate"] for r in stream(argv[2])
                 if r.get("type") == "eval_report" and not r.get("baseline")]
        answer = "%g" % max(rates) if rates else None
    elif cmd == "sources":
        seen = sorted({m["source"] for m in stream(argv[2]) if m.get("type") == "metrics"})
        answer = "\n".join(seen) if seen else None
    elif cmd == "published":
        v = published(argv[2], float(argv[3]))
        answer = None if v is None else "%d" % v
    elif cmd == "acts":
        answer = acts(argv[2], float(argv[3]), int(argv[4]))
    elif cmd == "goal":
        answer = None
        for r in stream(argv[2]):
            if r.get("type") != "eval_report" or r.get("baseline"):
                continue
            # libs/eval/evaluation.h: kPrecision* constants.
            if (r["position_success_rate"] >= 0.99 and r["steady_state_p95_mm"] <= 1.0 and
                    r["steady_state_max_mm"] <= 2.0 and r["tracking_max_mm"] <= 2.0):
                answer = "time_s=%.1f env_steps=%d updates=%d version=%d" % (
                    r["time_ns"] / 1e9 - float(argv[3]), r["env_steps"], r["updates"],
                    r["policy_version"])
                break
    elif cmd == "reached":
        answer = None
        for r in stream(argv[2]):
            if (r.get("type") == "eval_report" and not r.get("baseline") and
                    r["position_success_rate"] >= float(argv[4])):
                answer = "%.1f" % (r["time_ns"] / 1e9 - float(argv[3]))
                break
    elif cmd == "mean":
        t0, t1 = float(argv[5]), float(argv[6])
        values = [m["gauges"][argv[4]] for m in stream(argv[2])
                  if m.get("type") == "metrics" and m.get("source") == argv[3] and
                  argv[4] in m.get("gauges", {}) and t0 <= m["time_ns"] / 1e9 <= t1]
        while values and values[0] == 0:  # from the first nonzero one (replay warm-up)
            values.pop(0)
        answer = "%.1f" % (sum(values) / len(values)) if values else None
    elif cmd == "batches":
        answer = None
        with open(argv[2], errors="replace") as f:
            for line in f:
                m = re.search(r"transitions published in (\d+) batches", line)
                if m:
                    answer = m.group(1)
    else:
        print(__doc__, file=sys.stderr)
        return 2
    if answer is None:
        return 1
    print(answer)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
