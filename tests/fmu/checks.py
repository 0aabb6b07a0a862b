"""What the FMU's checks through FMPy share (`check_fmu.py`, `check_circuits.py`): a line per
check, the tally at the end, and the binary's run to compare with."""

import csv
import os
import subprocess
import sys
import tempfile

import numpy as np

results = []


def check(name, ok, detail=""):
    results.append(ok)
    print(f"{'ok' if ok else 'FAILED'}: {name}{': ' + detail if detail else ''}", flush=True)


def run_csv(binary, args):
    """The columns of `hydrodrive run ARGS --csv`, run by `binary`."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "run.csv")
        subprocess.run([binary, "run", *args, "--csv", path], check=True, capture_output=True)
        with open(path) as f:
            rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def finish():
    """The tally; the exit status 1 if a check failed."""
    failed = results.count(False)
    print(f"{len(results) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)
