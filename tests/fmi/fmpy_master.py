"""A fixed-step Jacobi master on FMPy for INTO-CPS multi-models, in the order
Maestro (and `platoon cosim`) use: an independent check of `platoon cosim`,
and the FMPy side of the README's speed table.

usage: fmpy_master.py MM.json COE.json FMU_DIR OUT.csv [REPEATS]

Order: instantiate every instance (each FMU file extracted once per instance),
setupExperiment(start, stop); the start value of every parameter (variability
fixed or tunable) that has one; the multi-model's parameters;
enterInitializationMode; the start value of every input that has one; one
exchange of outputs to inputs; exitInitializationMode; the row at t = start.
Then every step: get every output, set every connected input, doStep(t, h) on
every instance, t += h, the row. Writes Maestro's CSV (time, step-size, every
output as {Key}.instance.port, sorted) and prints the best wall time of
REPEATS runs (default 1), loading included, as `seconds per run: S`.
"""

import json
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def port(name):
    key, rest = name.split("}.", 1)
    inst, var = rest.split(".", 1)
    return key + "}", inst, var


def typed(v, text):
    if v.type == "Real":
        return float(text)
    if v.type in ("Integer", "Enumeration"):
        return int(text)
    if v.type == "Boolean":
        return text in (True, "true", "1", 1)
    return text


def setter(fmu, v):
    return {"Real": fmu.setReal, "Integer": fmu.setInteger, "Enumeration": fmu.setInteger,
            "Boolean": fmu.setBoolean, "String": fmu.setString}[v.type]


def getter(fmu, v):
    return {"Real": fmu.getReal, "Integer": fmu.getInteger, "Enumeration": fmu.getInteger,
            "Boolean": fmu.getBoolean}[v.type]


class Unit:
    def __init__(self, label, inst, path):
        self.label = label
        self.md = read_model_description(path, validate=False)
        self.dir = extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=inst)
        self.fmu.instantiate()

    def set(self, name, value):
        v = self.vars[name]
        setter(self.fmu, v)([v.valueReference], [typed(v, value)])

    def starts(self, params, inputs):
        for v in self.md.modelVariables:
            if v.start is None or v.name in params:
                continue
            is_param = v.causality == "parameter" and v.variability in ("fixed", "tunable")
            if (is_param and not inputs) or (v.causality == "input" and inputs):
                self.set(v.name, v.start)

    def outputs(self):
        return [v for v in self.md.modelVariables
                if v.causality == "output" and v.type in ("Real", "Integer", "Boolean", "Enumeration")]


def run(mm, coe, fmu_dir, out_path):
    start, end = float(coe.get("startTime", 0)), float(coe.get("endTime", 100))
    h = float(coe.get("algorithm", {}).get("size", 0.1))
    names = list(mm["connections"].items())
    labels = []
    for src, dsts in names:
        for p in [src] + dsts:
            k, i, _ = port(p)
            if (k, i) not in labels:
                labels.append((k, i))
    for p in mm.get("parameters", {}):
        k, i, _ = port(p)
        if (k, i) not in labels:
            labels.append((k, i))
    units = {(k, i): Unit(f"{k}.{i}", i, f"{fmu_dir}/{mm['fmus'][k]}") for k, i in labels}
    params = {}
    for p, val in mm.get("parameters", {}).items():
        k, i, var = port(p)
        params.setdefault((k, i), {})[var] = val
    links = []
    for src, dsts in names:
        k, i, var = port(src)
        for d in dsts:
            dk, di, dvar = port(d)
            links.append(((k, i), var, (dk, di), dvar))
    columns = sorted((f"{u.label}.{v.name}", key, v) for key, u in units.items() for v in u.outputs())
    values = {}
    # One getX call per unit and type, one setX call per unit and type.
    gets = {}
    for _, key, v in columns:
        gets.setdefault((key, v.type), []).append(v)
    sets = {}
    for skey, svar, dkey, dvar in links:
        dv = units[dkey].vars[dvar]
        sets.setdefault((dkey, dv.type), []).append(((skey, svar), dv))

    def get_all():
        for (key, ty), vs in gets.items():
            got = getter(units[key].fmu, vs[0])([v.valueReference for v in vs])
            for v, x in zip(vs, got):
                values[(key, v.name)] = x

    def exchange():
        for (dkey, ty), pairs in sets.items():
            fmu = units[dkey].fmu
            setter(fmu, pairs[0][1])([dv.valueReference for _, dv in pairs],
                                     [values[src] for src, _ in pairs])

    rows = []

    def row(t, step):
        rows.append([t, step] + [values[(key, v.name)] for _, key, v in columns])

    for key, u in units.items():
        u.fmu.setupExperiment(startTime=start, stopTime=end)
    for key, u in units.items():
        u.starts(params.get(key, {}), inputs=False)
        for var, val in params.get(key, {}).items():
            u.set(var, val)
    for u in units.values():
        u.fmu.enterInitializationMode()
    for key, u in units.items():
        u.starts(params.get(key, {}), inputs=True)
    get_all()
    exchange()
    for u in units.values():
        u.fmu.exitInitializationMode()
    get_all()
    t = start
    row(t, 0.0)
    for _ in range(int(round((end - start) / h))):
        exchange()
        for u in units.values():
            u.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        get_all()
        row(t, h)
    for u in units.values():
        u.fmu.terminate()
        u.fmu.freeInstance()
        shutil.rmtree(u.dir, ignore_errors=True)
    with open(out_path, "w") as f:
        f.write(",".join(["time", "step-size"] + [c[0] for c in columns]) + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) if not isinstance(x, bool) else str(x).lower() for x in r) + "\n")


def main():
    mm = json.load(open(sys.argv[1]))
    coe = json.load(open(sys.argv[2]))
    repeats = int(sys.argv[5]) if len(sys.argv) > 5 else 1
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(mm, coe, sys.argv[3], sys.argv[4])
        best = min(best, time.perf_counter() - t0)
    print(f"seconds per run: {best:.4f}", file=sys.stderr)


if __name__ == "__main__":
    main()
