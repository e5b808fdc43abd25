"""Per-step cost of attack FMUs under FMPy (the Python side of
fmi/benches/attack_step.rs): each step is setReal(input), doStep,
getReal(output), as a master does per unit.

usage: fmpy_bench.py FMU [FMU ...]     (e.g. Attack.fmu from `platoon fmu attack`,
                                        PyAttack.fmu from `pythonfmu build -f tests/fmi/PyAttack.py`)
"""

import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def per_step(path, steps=20000, repeats=5):
    md = read_model_description(path, validate=False)
    unzipdir = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["attack_time"], vr["attack_value"], vr["step_size"]], [0.0, 1.0, 0.1])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vin, vout = [vr["input"]], [vr["output"]]
    best = float("inf")
    t = 0.0
    out = [0.0]
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            fmu.setReal(vin, out)
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
            out = fmu.getReal(vout)
            t += 0.1
        best = min(best, (time.perf_counter() - start) / steps)
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    return best


def main():
    for path in sys.argv[1:]:
        print(f"{path}: {per_step(path) * 1e6:.2f} us per step under FMPy (best of 5 x 20000 steps)")


if __name__ == "__main__":
    main()
