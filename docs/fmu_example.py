import matplotlib.pyplot as plt
import numpy as np
from fmpy import simulate_fmu

# The load torque steps from 365 to 500 N·m at t = 1 s; everything else follows the preset.
step = np.array([(0.0, 365.0), (1.0, 365.0), (1.0, 500.0), (1.5, 500.0)],
                dtype=[("time", float), ("load_torque_nm", float)])
result = simulate_fmu("target/fmu/hydrodrive.fmu", start_values={"preset": "paper-160-ideal"},
                      stop_time=1.5, output_interval=5e-4, input=step,
                      output=["p1_mpa", "m2_nm", "n2_rpm"])
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6))
for ax, (name, label) in zip(axes, [("p1_mpa", "p1 [MPa]"), ("m2_nm", "M2 [N·m]"), ("n2_rpm", "n2 [rpm]")]):
    ax.plot(result["time"], result[name]), ax.set_ylabel(label), ax.grid(alpha=0.3)
axes[-1].set_xlabel("t [s]"), fig.tight_layout(), fig.savefig("screenshots/fmu_step.png", dpi=80)
