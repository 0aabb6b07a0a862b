import matplotlib.pyplot as plt
import numpy as np
from fmpy import simulate_fmu

step = np.array([(0, 365.0), (1, 365.0), (1, 500.0), (1.5, 500.0)],  # load torque [N·m] steps at 1 s
                dtype=[("time", float), ("load_torque_nm", float)])
r = simulate_fmu("target/fmu/hydrodrive.fmu", start_values={"preset": "paper-160-ideal"}, stop_time=1.5,
                 output_interval=5e-4, input=step, output=["p1_mpa", "m2_nm", "n2_rpm"])
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6))
for ax, name in zip(axes, ["p1_mpa", "m2_nm", "n2_rpm"]):
    ax.plot(r["time"], r[name]), ax.set_ylabel(name), ax.grid(alpha=0.3)
axes[-1].set_xlabel("t_s"), fig.tight_layout(), fig.savefig("screenshots/fmu_step.png", dpi=80)
