"""Validate and simulate FMUs with FMPy, as the tests in tests/fmi_fmpy.rs ask.

usage: fmpy_check.py JOBS.json

JOBS.json: {"jobs": [{"fmu": path, "out": csv path, "stop_time": T, "step": h,
                      "start_values": {name: value}, "inputs": {name: [v_0, v_1, ...]},
                      "validate": true}]}
Inputs are sampled at t_k = k * step (FMPy interpolates between samples and
hits them exactly at the communication points). Prints a JSON object
{fmu: [problems]} of what fmpy.validation found.
"""

import json
import sys

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu


def main():
    with open(sys.argv[1]) as f:
        jobs = json.load(f)["jobs"]
    problems = {}
    for job in jobs:
        fmu = job["fmu"]
        validate = job.get("validate", True)
        problems[fmu] = validate_fmu(fmu) if validate else []
        step = job["step"]
        inputs = job.get("inputs") or {}
        signal = None
        if inputs:
            n = len(next(iter(inputs.values())))
            dtype = [("time", np.float64)] + [(k, np.float64) for k in inputs]
            signal = np.zeros(n, dtype=dtype)
            signal["time"] = [k * step for k in range(n)]
            for k, v in inputs.items():
                signal[k] = v
        result = simulate_fmu(
            fmu,
            validate=validate,
            start_time=0.0,
            stop_time=job["stop_time"],
            step_size=step,
            output_interval=step,
            start_values=job.get("start_values") or {},
            input=signal,
        )
        names = result.dtype.names
        with open(job["out"], "w") as out:
            out.write(",".join(names) + "\n")
            for row in result:
                out.write(",".join(repr(float(row[n])) for n in names) + "\n")
    print(json.dumps(problems))


if __name__ == "__main__":
    main()
