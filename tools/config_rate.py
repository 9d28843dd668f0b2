#!/usr/bin/python3
"""Seconds and steps per unit strain of finished runs, read from their own files, as JSON lines
for the benchmark summary (tools/run_bench.sh: the "config" rows).

    tools/config_rate.py LABEL RUN.h5 THREADS [FROM]

Uses /observables/wall_time (wall seconds of the run up to each output) and the step counter of
/observables/strain over strain >= FROM (default: a tenth of the run's last strain, so the start-up
and the first neighbour list are left out): s per unit strain = d(wall_time) / d(strain), steps per
unit strain = d(step) / d(strain). Prints one line {"bench": "config", "label", "status",
"values", and the machine fields the other rows carry}; status INVALID when the run is not
complete or the window has fewer than two outputs. Exit status 0, or 2 on bad arguments.
"""
import datetime
import json
import os
import platform
import subprocess
import sys

import h5py
import numpy as np


def git_hash():
    try:
        h = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
                           text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "-uno"], capture_output=True,
                               text=True).stdout.strip()
        return h + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv):
    if len(argv) not in (4, 5):
        print(__doc__.strip().splitlines()[3].strip(), file=sys.stderr)
        return 2
    label, path, threads = argv[1], argv[2], int(argv[3])
    if not os.path.isfile(path):
        print("config_rate: no file %s" % path, file=sys.stderr)
        return 2
    o = h5py.File(path, "r")["observables"]
    status = o.attrs.get("status", b"")
    status = status.decode() if isinstance(status, bytes) else str(status)
    g = o["strain/value"][()]
    steps = o["strain/step"][()]
    wall = o["wall_time/value"][()] if "wall_time" in o else np.array([])
    start = float(argv[4]) if len(argv) == 5 else 0.1 * (g[-1] if len(g) else 0.0)
    sel = np.nonzero(g >= start)[0]
    values = {"threads": threads, "strain_from": start}
    ok = status == "complete" and len(sel) >= 2 and len(wall) == len(g)
    if ok:
        a, b = sel[0], sel[-1]
        dg = g[b] - g[a]
        values.update(strain_to=float(g[b]), s_per_strain=float((wall[b] - wall[a]) / dg),
                      steps_per_strain=float((steps[b] - steps[a]) / dg),
                      ms_per_step=float(1e3 * (wall[b] - wall[a]) / max(1, steps[b] - steps[a])))
    row = {"bench": "config", "label": label, "status": "VALID" if ok else "INVALID",
           "values": values, "host": platform.node(), "cpu": cpu_name(), "ncpu": os.cpu_count(),
           "threads": threads, "compiler": "", "flags": "", "git": git_hash(),
           "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}
    print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
