"""Circuits' FMUs as an importer sees them, through FMPy: each validated and dumped, simulated
against `hydrodrive run --preset <circuit> --csv`, and driven by an input step against
`run --change` at the same instant; two circuits' FMUs in one process each as alone.

    python tests/fmu/check_circuits.py target/debug/hydrodrive target/fmu/hydrodrive-circuit-*.fmu

The circuit is the FMU's modelName (a shipped circuit's name).
"""

import contextlib
import io
import sys

import numpy as np
from fmpy import dump, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from checks import check, finish, run_csv

BINARY, FMUS = sys.argv[1], sys.argv[2:]
TOLERANCE = 1e-6  # of each output's range
# An input step per circuit: (input, instant s, value before, value after, the keys the input
# sets, as `hydrodrive run` takes them: {key: True for the input's value, or a held value}).
STEPS = {
    "circuit-water-hammer": ("valve_position", 0.5, 1.0, 0.5,
                             {"valve.position_from": True, "valve.position_to": True}),
    "circuit-cylinder": ("lift_load_n", 1.0, 19620.0, 30000.0, {"lift.load_n": True}),
    "circuit-meter-in": ("pump_feed_lpm", 1.0, 20.0, 30.0,
                         {"pump.feed_lpm": True, "pump.ripple_depth": 0.0}),
    "circuit-accumulator": ("motor_load_torque_nm", 1.0, 365.0, 500.0,
                            {"motor.load_torque_nm": True, "motor.load_rise_s": 0.0,
                             "motor.load_ripple_nm": 0.0}),
}


def worst(result, references, columns):
    """The worst output's error as a fraction of its range: each row against the first
    reference whose rows it is in, [(reference, row mask)], on the reference's time grid."""
    t = references[0][0]["t_s"]
    assert len(result["time"]) == len(t), (len(result["time"]), len(t))
    assert np.max(np.abs(result["time"] - t)) < 1e-9
    errors = []
    for c in columns:
        got = np.asarray(result[c], dtype=float)
        for reference, rows in references:
            span = max(np.ptp(reference[c]), 1e-12)
            errors.append((float(np.max(np.abs(got[rows] - reference[c][rows]), initial=0.0)) / span, c))
    err, column = max(errors)
    return err, (column if err > 0 else "none (every column the same to the bit)")


def keys(spec, value):
    """`--set`/`--change` values of an input at `value`: {key: value}."""
    return {k: (value if v is True else v) for k, v in spec.items()}


for fmu in FMUS:
    md = read_model_description(fmu)
    name = md.modelName
    problems = validate_fmu(fmu)
    check(f"{name}: fmpy validate", not problems, "; ".join(problems))
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        dump(fmu)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    parameters = [v for v in md.modelVariables if v.causality == "parameter"]
    # dump shortens long names to its column: the count and the outputs' names are checked.
    dumped = text.getvalue()
    check(f"{name}: fmpy dump", f"Model Name         {name}" in dumped
          and f"Variables          {len(md.modelVariables)}" in dumped
          and all(o in dumped for o in outputs if len(o) <= 18),
          f"{len(parameters)} parameters, {len(inputs)} inputs ({', '.join(inputs)}), "
          f"{len(outputs)} outputs")
    stop = float(md.defaultExperiment.stopTime)
    h = float(md.defaultExperiment.stepSize)

    # Unconnected: `hydrodrive run`'s CSV, every column.
    result = simulate_fmu(fmu, stop_time=stop, output_interval=h, output=outputs)
    reference = run_csv(BINARY, ["--preset", name])
    check(f"{name}: the outputs are the CSV's columns", outputs == [c for c in reference if c != "t_s"])
    err, column = worst(result, [(reference, slice(None))], outputs)
    check(f"{name} against `hydrodrive run --csv`", err <= TOLERANCE,
          f"worst column {column}: {err:.1e} of its range (allowed {TOLERANCE:.0e}), {len(reference['t_s'])} rows")

    # An input step. FMPy sets a connected input from initialization on, so up to the step the
    # run is `--set` of the input's keys at the first value; from the step on, `--change` there.
    if name not in STEPS:
        continue
    u, at, before, after, spec = STEPS[name]
    table = np.array([(0.0, before), (at, before), (at, after), (stop, after)],
                     dtype=[("time", np.float64), (u, np.float64)])
    result = simulate_fmu(fmu, stop_time=stop, output_interval=h, input=table, output=outputs)
    sets = sum((["--set", f"{k}={v}"] for k, v in keys(spec, before).items()), [])
    changes = sum((["--change", f"{at}:{k}={v}"] for k, v in keys(spec, after).items()), [])
    held = run_csv(BINARY, ["--preset", name, *sets])
    changed = run_csv(BINARY, ["--preset", name, *sets, *changes])
    t = changed["t_s"]
    upto = t <= at + 1e-9
    err, column = worst(result, [(held, upto), (changed, ~upto)], outputs)
    moved = max(np.max(np.abs(changed[c][~upto] - held[c][~upto])) / max(np.ptp(changed[c]), 1e-12)
                for c in outputs)
    check(f"{name}: {u} {before:g} -> {after:g} at {at} s against `run --change {at}:...`",
          err <= TOLERANCE and moved > 1e-3,
          f"worst column {column}: {err:.1e} of its range; the step moves the run by {moved:.2f} of a range")

# Two circuits' FMUs in one process, stepped in turn, each as alone.
if len(FMUS) >= 2:
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    def slave(fmu, tag):
        md = read_model_description(fmu)
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=tag)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        return s, vrs

    pair, n, h = FMUS[:2], 1000, 1e-3
    alone = []
    for fmu in pair:
        s, vrs = slave(fmu, "alone")
        rows = [s.getReal(vrs)]
        for k in range(n):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.getReal(vrs))
        s.terminate()
        s.freeInstance()
        alone.append(rows)
    both = [slave(fmu, "together") for fmu in pair]
    together = [[s.getReal(vrs)] for s, vrs in both]
    for k in range(n):
        for (s, vrs), rows in zip(both, together):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.getReal(vrs))
    for s, _ in both:
        s.terminate()
        s.freeInstance()
    names = [read_model_description(f).modelName for f in pair]
    check(f"two circuits in one process ({' and '.join(names)}), stepped in turn, each as alone",
          all(a == b for a, b in zip(alone, together)),
          ", ".join(f"{m}: {'the same' if a == b else 'DIFFERENT'}" for m, a, b in zip(names, alone, together)))

finish()
