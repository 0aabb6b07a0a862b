"""The FMU as an importer sees it, through FMPy: validated, simulated against `hydrodrive run`,
driven by an input step against the live engine's change at the same instant, refused with a
message (and the Python process living on), read in initialization mode, run without a stop
time, set to every parameter's declared bounds, run as two instances in one process, and run
for 600 s of co-simulation with flat memory.

    python tests/fmu/check_fmu.py target/fmu/hydrodrive.fmu target/debug/hydrodrive
"""

import sys

from ctypes import byref

import fmpy.fmi2
import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from checks import check, finish, run_csv

FMU, BINARY = sys.argv[1], sys.argv[2]
OUTPUTS = ["p1_mpa", "m2_nm", "n2_rpm", "q1_lpm", "q2_lpm", "q3_lpm", "valve_x_mm", "e_mpa", "mc_nm"]
TOLERANCE = 1e-4  # of each signal's range
# A feed no line could take: the pressure runs away until the solver cannot step.
SOLVER_BREAKING_FEED_LPM = 1e300


def compare(name, fmu_result, reference, columns, rows=None):
    """Every column within TOLERANCE of its range, on the reference's time grid."""
    t = reference["t_s"]
    assert len(fmu_result["time"]) == len(t), (len(fmu_result["time"]), len(t))
    assert np.max(np.abs(fmu_result["time"] - t)) < 1e-9
    worst = []
    for c in columns:
        ref, got = reference[c], np.asarray(fmu_result[c], dtype=float)
        if rows is not None:
            ref, got = ref[rows], got[rows]
        span = max(np.ptp(reference[c]), 1e-12)
        err = np.max(np.abs(got - ref)) / span
        worst.append((err, c))
    err, c = max(worst)
    check(name, err <= TOLERANCE, f"worst column {c}: {err:.2e} of its range (allowed {TOLERANCE:.0e})")


# 1. The archive and its modelDescription.xml.
problems = validate_fmu(FMU)
check("fmpy validate", not problems, "; ".join(problems))

# 2. Unconnected, the FMU reproduces `hydrodrive run`, the stage column too.
for preset, sets in [
    ("paper-160-ideal", {}),
    ("paper-630-operating", {}),
    ("paper-160-operating", {"fluid.air_content_pct": 2.5, "valve.damping_n_s_per_m": 4000.0}),
]:
    start = {"preset": preset, **sets}
    result = simulate_fmu(FMU, start_values=start, stop_time=1.5, output_interval=5e-4,
                          output=OUTPUTS + ["stage"])
    reference = run_csv(BINARY, ["--preset", preset, *sum((["--set", f"{k}={v}"] for k, v in sets.items()), [])])
    compare(f"{preset} {sets or ''} against `hydrodrive run --csv`".replace("  ", " "), result,
            reference, OUTPUTS + ["stage"])

# 3. A step of the load-torque input at t = 1 s, against the live engine's change at 1 s
#    (`run --change`, which is the live engine's step: tests/engine.rs checks the two agree).
step = np.array([(0.0, 365.0), (1.0, 365.0), (1.0, 500.0), (1.5, 500.0)],
                dtype=[("time", np.float64), ("load_torque_nm", np.float64)])
result = simulate_fmu(FMU, start_values={"preset": "paper-160-ideal"}, stop_time=1.5,
                      output_interval=5e-4, input=step, output=OUTPUTS)
reference = run_csv(BINARY, ["--preset", "paper-160-ideal", "--change", "1.0:load.torque_nm=500"])
compare("load torque step 365 -> 500 N·m at 1 s against the live engine's change", result, reference,
        ["m2_nm", "n2_rpm", "p1_mpa", "mc_nm"])
after = reference["t_s"] > 1.05
check("the step moves M2 and n2", reference["m2_nm"][after].mean() > 450 and
      result["n2_rpm"][-1] < reference["n2_rpm"][reference["t_s"] < 1.0][-1] - 1.0)

# 4. Refusals come back as fmi2Error with a message through the importer's logger; the Python
#    process lives on.
md = read_model_description(FMU)
unzipped = extract(FMU)
messages = []


def logger(_env, _name, status, _category, message):
    messages.append((status, message.decode() if isinstance(message, bytes) else str(message)))


callbacks = fmpy.fmi2.fmi2CallbackFunctions()
callbacks.logger = fmpy.fmi2.fmi2CallbackLoggerTYPE(logger)
callbacks.allocateMemory = fmpy.fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.fmi2.calloc)
callbacks.freeMemory = fmpy.fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.fmi2.free)
addLoggerProxy(byref(callbacks))


def slave(name):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate(loggingOn=True, callbacks=callbacks)
    return s


def stepped(name, stop_time):
    """An instance initialised and stepped once, 10 ms."""
    s = slave(name)
    s.setupExperiment(startTime=0.0, stopTime=stop_time)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    return s


def refused(name, call, needle):
    messages.clear()
    try:
        call()
        check(name, False, "no error was returned")
    except Exception as e:  # FMPy raises on fmi2Error
        text = " | ".join(m for st, m in messages if st == 3)
        check(name, needle in text, f"{type(e).__name__}, logged: {text}")


vr = {v.name: v.valueReference for v in md.modelVariables}

s = slave("bad-value")
refused("a parameter out of range", lambda: s.setReal([vr["valve.preload_mm"]], [-1.0]), "valve.preload_mm")
s.freeInstance()

s = stepped("after-terminate", stop_time=0.1)
s.terminate()
refused("fmi2DoStep after fmi2Terminate",
        lambda: s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01), "after fmi2Terminate")
s.freeInstance()

s = stepped("solver-failure", stop_time=1.0)
s.setReal([vr["pump_feed_lpm"]], [SOLVER_BREAKING_FEED_LPM])
refused("a solver failure",
        lambda: s.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01), "the simulation failed")
s.freeInstance()
check("the Python process lives on after the errors", True)

# 5. What other masters do: read the outputs in initialization mode, give no stop time, set
#    every parameter to its declared bounds, run two instances in one process.
outputs = [vr[c] for c in OUTPUTS]


def initialising(name, preset, sets, stop_time):
    """An instance in initialization mode with `preset` and `sets`."""
    s = slave(name)
    s.setupExperiment(startTime=0.0, stopTime=stop_time)
    s.enterInitializationMode()
    s.setString([vr["preset"]], [preset])
    for k, v in sets.items():
        s.setReal([vr[k]], [v])
    return s


def observed(s, h, n):
    """Outputs and stage at every communication point of `n` steps of `h`, from t = 0."""
    rows = [s.getReal(outputs) + s.getInteger([vr["stage"]])]
    for k in range(n):
        s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        rows.append(s.getReal(outputs) + s.getInteger([vr["stage"]]))
    return rows


sets = {"fluid.air_content_pct": 2.5, "pump.feed_lpm": 120.0}
s = initialising("init-read", "paper-160-operating", sets, stop_time=1.5)
in_init = s.getReal(outputs) + s.getInteger([vr["stage"]])
s.exitInitializationMode()
at_start = s.getReal(outputs) + s.getInteger([vr["stage"]])
s.terminate()
s.freeInstance()
reference = run_csv(BINARY, ["--preset", "paper-160-operating", *sum((["--set", f"{k}={v}"] for k, v in sets.items()), [])])
first = [reference[c][0] for c in OUTPUTS + ["stage"]]
worst = max(abs(a - b) / max(np.ptp(reference[c]), 1e-12) for a, b, c in zip(in_init, first, OUTPUTS + ["stage"]))
check("outputs and stage read in initialization mode are the start's", in_init == at_start and worst <= TOLERANCE,
      f"the same as after fmi2ExitInitializationMode: {in_init == at_start}; against `hydrodrive run --csv`'s "
      f"first row: {worst:.2e} of the range")

h, n = 5e-4, 3000
runs = {}
for stop_time in [1.5, None]:
    s = initialising(f"stop-{stop_time}", "paper-160-ideal", {}, stop_time)
    s.exitInitializationMode()
    runs[stop_time] = observed(s, h, n)
    s.terminate()
    s.freeInstance()
reference = run_csv(BINARY, ["--preset", "paper-160-ideal"])
stages = np.array([r[-1] for r in runs[None]])
check("no stop time: the same outputs and stages as with one", runs[None] == runs[1.5]
      and np.array_equal(stages, reference["stage"]),
      f"bit for bit: {runs[None] == runs[1.5]}; stages 1-4 as `hydrodrive run --csv`'s: "
      f"{np.array_equal(stages, reference['stage'])}")

s = slave("bounds")
refused_at = []
for v in md.modelVariables:
    if v.causality == "parameter" and v.type == "Real":
        for bound in [v.min, v.max]:
            try:
                s.setReal([v.valueReference], [float(bound)])
            except Exception:  # FMPy raises on fmi2Error
                refused_at.append(f"{v.name} = {bound}")
s.freeInstance()
check("every parameter is accepted at its declared min and max", not refused_at, ", ".join(refused_at))

pair = {"a": ("paper-160-ideal", {"valve.preload_mm": 1.5}, 1.0),
        "b": ("paper-160-operating", {"fluid.air_content_pct": 2.5}, None)}
h, n = 2e-3, 500
alone = {}
for name, (preset, sets, stop_time) in pair.items():
    s = initialising(f"{name}-alone", preset, sets, stop_time)
    s.exitInitializationMode()
    alone[name] = observed(s, h, n)
    s.terminate()
    s.freeInstance()
both = {name: initialising(f"{name}-together", *setup) for name, setup in pair.items()}
together = {name: [] for name in pair}
for s in both.values():
    s.exitInitializationMode()
for k in range(n + 1):
    for name, s in both.items():
        if k > 0:
            s.doStep(currentCommunicationPoint=(k - 1) * h, communicationStepSize=h)
        together[name].append(s.getReal(outputs) + s.getInteger([vr["stage"]]))
for s in both.values():
    s.terminate()
    s.freeInstance()
check("two instances in one process, stepped in turn, each as alone",
      alone["a"] != alone["b"] and all(together[k] == alone[k] for k in pair),
      ", ".join(f"{k}: {'the same' if together[k] == alone[k] else 'DIFFERENT'}" for k in pair))

# 6. 600 s of co-simulation at 1 ms communication steps: the memory stays flat.


def rss_kb():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS"))


s = slave("long")
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.setString([vr["preset"]], ["paper-160-operating"])
s.exitInitializationMode()
h, t, marks = 1e-3, 0.0, {}
for k in range(600_000):
    s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    t = (k + 1) * h
    values = s.getReal(outputs)
    if k + 1 in (60_000, 600_000):
        marks[k + 1] = rss_kb()
s.terminate()
s.freeInstance()
growth = marks[600_000] - marks[60_000]
check("600 s at 1 ms steps keeps memory flat", growth < 2048 and np.all(np.isfinite(values)),
      f"RSS {marks[60_000]} kB at 60 s, {marks[600_000]} kB at 600 s ({growth:+d} kB)")

finish()
