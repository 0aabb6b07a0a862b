#!/usr/bin/env python3
"""Opens hydrodrive's recordings with the official Rerun tools of the SDK's version.

1. `rerun rrd verify` passes on a run, on a sweep and on a circuit's run, with no warning.
2. Every scalar column read back through Rerun's Python reader equals the CSV of the same run.

Usage: rerun_check.py HYDRODRIVE_BINARY   (CI: .ci/run; needs pip install "rerun-sdk[datafusion]==0.36.3")
"""
import csv
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import rerun as rr
from rerun.experimental import RrdReader

EXPECTED_VERSION = "0.36.3"
# CSV column -> entity path, as crates/hydrodrive-core/src/signals.rs writes them.
COLUMNS = {
    "p1_mpa": "/pressure/p1",
    "m2_nm": "/torque/m2",
    "n2_rpm": "/speed/n2",
    "q1_lpm": "/flow/q1",
    "q2_lpm": "/flow/q2",
    "q3_lpm": "/flow/q3",
    "valve_x_mm": "/valve/x",
    "e_mpa": "/fluid/e",
    "mc_nm": "/load/mc",
}


def run(*args):
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"FAILED: {' '.join(map(str, args))}\n{done.stdout}\n{done.stderr}")
    return done


def verify(path):
    done = run("rerun", "rrd", "verify", str(path))
    out = done.stdout + done.stderr
    if "warn" in out.lower():
        sys.exit(f"FAILED: rerun rrd verify warned on {path}:\n{out}")
    print(f"rerun rrd verify {path.name}: {out.strip().splitlines()[-1] if out.strip() else 'ok'}")


def main():
    binary = sys.argv[1]
    if rr.__version__ != EXPECTED_VERSION:
        sys.exit(f"FAILED: rerun-sdk {rr.__version__} installed, {EXPECTED_VERSION} expected")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        rrd, trace_csv = d / "run.rrd", d / "run.csv"
        run(binary, "run", "--preset", "paper-160-operating", "--rrd", rrd, "--csv", trace_csv)
        verify(rrd)
        sweep = d / "sweep.rrd"
        run(binary, "sweep", "--vary", "fluid.air_content_pct=0:2:3", "--vary", "preset=prg22-160,prg22-630", "--rrd", sweep)
        verify(sweep)
        circuit = d / "circuit.rrd"
        run(binary, "run", "--preset", "circuit-water-hammer", "--rrd", circuit)
        verify(circuit)

        rows = list(csv.DictReader(open(trace_csv)))
        store = RrdReader(str(rrd)).stream().collect()
        table = store.reader(index="sim_time", contents="/**").to_arrow_table()
        names = table.column_names
        n_checked = 0
        for col, entity in COLUMNS.items():
            name = f"{entity}:Scalars:scalars"
            if name not in names:
                sys.exit(f"FAILED: no column {name}; the recording has {names}")
            cells = table.column(name).to_pylist()
            values = [c[0] for c in cells if c]
            expected = [float(r[col]) for r in rows]
            if len(values) != len(expected):
                sys.exit(f"FAILED: {entity} has {len(values)} samples, the CSV {len(expected)}")
            worst = max(abs(a - b) / max(1.0, abs(b)) for a, b in zip(values, expected))
            if not worst <= 1e-12:
                sys.exit(f"FAILED: {entity} differs from CSV column {col} by {worst:.3e} (relative)")
            n_checked += len(values)
        # The index also holds the stage marks' times (t_close lies between samples): compare the
        # times of the rows that carry samples.
        times = table.column("sim_time").to_pylist()
        p1_cells = table.column("/pressure/p1:Scalars:scalars").to_pylist()
        t_csv = [float(r["t_s"]) for r in rows]
        t_rrd = [t.total_seconds() if hasattr(t, "total_seconds") else t / 1e9 for t, c in zip(times, p1_cells) if c]
        if len(t_rrd) != len(t_csv) or any(not math.isclose(a, b, abs_tol=1e-9) for a, b in zip(t_rrd, t_csv)):
            sys.exit("FAILED: sim_time does not match the CSV's t_s")
        print(f"{len(COLUMNS)} scalar columns, {n_checked} values: the Python reader equals the CSV")
    print("official Rerun tools: all checks pass")


if __name__ == "__main__":
    main()
