"""The robot-side cost of the climbing frequency: gait.update_phase on the NumPy path (mjx_digit.fastnp, as
deploy.Controller runs it) with the stair task's controller, climb_frequency 3.0 against None, alternating
blocks in one process on one core; median microseconds per call. Prints one JSON object.

    python experiments/results/stair_heading_s43/step_rate_cost.py
"""
import dataclasses, json, os, platform, time
import numpy as np
from mjx_digit import fastnp as xp, gait
from mjx_digit.config import control_config
from mjx_digit.state import RobotState

if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {0})
on = control_config("stair")
off = dataclasses.replace(on, climb_frequency=None)
z3 = np.zeros(3)
robot = RobotState(rpy=z3, gyro=z3, vel=z3, q=np.zeros((2, 8)), qd=np.zeros((2, 8)), spring=np.array([-0.01, -0.016]),
                   toe=np.array([[0.05, 0.1, -0.85], [-0.05, -0.1, -0.9]]), foot_rp=np.zeros((2, 2)))
gs = gait.init_gait(robot, np)._replace(tau=np.asarray(0.3), climb=np.asarray(0.12), time=np.asarray(5.0))
times = {"on": [], "off": []}
for block in range(40):
    for name, cfg in (("on", on), ("off", off)) if block % 2 else (("off", off), ("on", on)):
        t0 = time.perf_counter()
        for _ in range(500):
            gait.update_phase(gs, robot, cfg, xp)
        times[name].append((time.perf_counter() - t0) / 500 * 1e6)
print(json.dumps({"what": "gait.update_phase, NumPy path, stair controller", "cpu": platform.processor() or platform.machine(),
                  "us_median_climb_frequency_3": round(float(np.median(times["on"])), 2),
                  "us_median_climb_frequency_off": round(float(np.median(times["off"])), 2)}))
