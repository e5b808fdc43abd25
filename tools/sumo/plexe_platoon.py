#!/usr/bin/env python3
"""Run a straight single-lane Plexe platoon in Eclipse SUMO and write its trace.

This is the SUMO side of platoon's conformance with Plexe (issue 10): SUMO's
own `CC` car-following model (src/microsim/cfmodels/MSCFModel_CC.cpp) runs a
leader driven by a piecewise-constant commanded acceleration (Plexe's "fixed
acceleration", parameter `ccfa`) and N-1 followers that all use one of
Plexe's controllers (ACC, CACC, PLOEG, FLATBED) with auto-feeding (`ccaf`) of
the leader's and the predecessor's data at full precision. One CSV row per
SUMO step: every vehicle's position, speed, actual and commanded acceleration.
The semantics SUMO applies are written down in docs/sumo-cc.md.

Only the standard library and the PyPI packages eclipse-sumo / libsumo (or
traci) are used; .ci/sumo-setup.sh installs them.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

# Plexe's controller codes (CC_Const.h, enum ACTIVE_CONTROLLER).
CONTROLLERS = {"acc": 1, "cacc": 2, "ploeg": 4, "flatbed": 6}
LEADER = "leader"
EDGE = "road"


# --------------------------------------------------------------------------
# Finding SUMO
# --------------------------------------------------------------------------

def find_sumo_home() -> Path:
    """SUMO_HOME if set, else the directory of the installed `sumo` package.

    The PyPI wheel eclipse-sumo ships SUMO inside the Python package `sumo`
    (binaries in sumo/bin, data in sumo/data), so nothing global has to be set.
    """
    env = os.environ.get("SUMO_HOME")
    if env:
        return Path(env)
    try:
        import sumo  # type: ignore[import-not-found]  # (this sets SUMO_HOME in os.environ)
    except ImportError as err:
        raise SystemExit("plexe_platoon: SUMO not found: set SUMO_HOME or run .ci/sumo-setup.sh") from err
    return Path(sumo.SUMO_HOME)


def sumo_binary(home: Path, name: str) -> str:
    """Path of a SUMO executable (sumo, netconvert) under SUMO_HOME/bin."""
    exe = home / "bin" / name
    if not exe.exists():
        raise SystemExit(f"plexe_platoon: {exe} does not exist")
    return str(exe)


def load_backend(choice: str) -> tuple[Any, str]:
    """The TraCI implementation: libsumo (in-process, fast) or traci (socket)."""
    if choice in ("auto", "libsumo"):
        try:
            import libsumo  # type: ignore[import-not-found]
            return libsumo, "libsumo"
        except ImportError:
            if choice == "libsumo":
                raise
    import traci  # type: ignore[import-not-found]
    return traci, "traci"


# --------------------------------------------------------------------------
# Scenario
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Segment:
    """Commanded leader acceleration `accel` from time `start_ms` on."""
    start_ms: int
    accel: float


def parse_profile(text: str) -> list[Segment]:
    """Parse "t0:a0,t1:a1,..." (seconds, m/s^2), sorted, first at t=0.

    Times are kept in integer milliseconds, as SUMO keeps its clock
    (SUMOTime), so that a breakpoint falls exactly on a step. Values are
    limited to 6 significant digits so that any re-implementation reads the
    same double from the same decimal text (SUMO receives repr(value)).
    """
    segments = []
    for item in text.split(","):
        t, a = item.split(":")
        accel = float(a)
        if float(f"{accel:.6g}") != accel:
            raise SystemExit(f"plexe_platoon: profile value {a} has more than 6 significant digits")
        segments.append(Segment(round(float(t) * 1000), accel))
    segments.sort(key=lambda s: s.start_ms)
    if not segments or segments[0].start_ms != 0:
        segments.insert(0, Segment(0, 0.0))
    return segments


def accel_at(profile: Sequence[Segment], t_ms: int) -> float:
    """The profile's value on [t_i, t_{i+1}) containing t_ms."""
    value = profile[0].accel
    for seg in profile:
        if seg.start_ms <= t_ms:
            value = seg.accel
    return value


def equilibrium_gap(args: argparse.Namespace) -> float:
    """Bumper-to-bumper gap at which the controller commands 0 at v0.

    ACC: -gap + T v + 2 = 0; PLOEG: gap = 2 + h v; CACC: gap = spacing;
    FLATBED: gap = d (all speeds equal). See docs/sumo-cc.md.
    """
    if args.controller == "acc":
        return 2 + args.acc_headway * args.speed
    if args.controller == "ploeg":
        return 2 + args.ploeg_h * args.speed
    if args.controller == "cacc":
        return args.cacc_spacing
    return args.flatbed_d


def vehicle_ids(cars: int) -> list[str]:
    """leader, car1, ..., car{N-1}: the CSV's column prefixes."""
    return [LEADER] + [f"car{i}" for i in range(1, cars)]


def start_positions(args: argparse.Namespace) -> list[float]:
    """Front-bumper positions: leader ahead, each follower at the equilibrium gap."""
    gap = equilibrium_gap(args)
    last = args.length + 10.0
    xs = [last + (args.cars - 1 - i) * (args.length + gap) for i in range(args.cars)]
    return xs


# --------------------------------------------------------------------------
# SUMO input files
# --------------------------------------------------------------------------

def road_length(args: argparse.Namespace, profile: Sequence[Segment], x0: float) -> float:
    """Long enough that no car reaches the end of the road.

    The leader is never faster than v0 plus the integral of the profile's
    positive part; followers overshoot it by a few m/s at most, hence the
    margin. A car that arrives would leave the trace (checked in `run`).
    """
    end_ms = round(args.duration * 1000)
    gain = 0.0
    for seg, nxt in zip(profile, list(profile[1:]) + [Segment(end_ms, 0.0)]):
        span = max(0, min(nxt.start_ms, end_ms) - seg.start_ms) / 1000
        gain += max(seg.accel, 0.0) * span
    vmax = args.speed + gain + 20.0
    return float(math.ceil(x0 + vmax * args.duration + 1000.0))


def write_network(home: Path, workdir: Path, length: float, speed_limit: float) -> Path:
    """One straight edge of one lane from (0,0) to (length,0), built by netconvert."""
    nodes = workdir / "road.nod.xml"
    edges = workdir / "road.edg.xml"
    net = workdir / "road.net.xml"
    nodes.write_text(
        '<nodes>\n'
        '  <node id="a" x="0" y="0"/>\n'
        f'  <node id="b" x="{length}" y="0"/>\n'
        '</nodes>\n')
    edges.write_text(
        '<edges>\n'
        f'  <edge id="{EDGE}" from="a" to="b" numLanes="1" speed="{speed_limit}"/>\n'
        '</edges>\n')
    subprocess.run([sumo_binary(home, "netconvert"), "--node-files", str(nodes),
                    "--edge-files", str(edges), "--output-file", str(net),
                    "--no-turnarounds", "true", "--no-warnings", "true"],
                   check=True, stdout=subprocess.DEVNULL)
    return net


def vtype_xml(args: argparse.Namespace) -> str:
    """The CC vType: every attribute MSCFModel_CC reads, plus the vehicle's limits."""
    attrs = {
        "id": "platoon", "carFollowModel": "CC", "lanesCount": "1",
        "length": repr(args.length), "minGap": "0", "accel": repr(args.accel),
        "decel": repr(args.decel),
        "maxSpeed": repr(args.max_speed), "speedFactor": "1", "speedDev": "0",
        "sigma": "0", "tauEngine": repr(args.tau), "c1": repr(args.cacc_c1),
        "xi": repr(args.cacc_xi), "omegaN": repr(args.cacc_omega_n),
        "constSpacing": repr(args.cacc_spacing), "lambda": repr(args.acc_lambda),
        "ploegH": repr(args.ploeg_h), "ploegKp": repr(args.ploeg_kp),
        "ploegKd": repr(args.ploeg_kd), "flatbedKa": repr(args.flatbed_ka),
        "flatbedKv": repr(args.flatbed_kv), "flatbedKp": repr(args.flatbed_kp),
        "flatbedH": repr(args.flatbed_h), "flatbedD": repr(args.flatbed_d),
        "ccAccel": repr(args.cc_accel), "ccDecel": repr(args.cc_decel),
    }
    body = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    return f"  <vType {body}/>\n"


def write_routes(args: argparse.Namespace, workdir: Path) -> Path:
    """The vType and the one-edge route; vehicles are added through TraCI."""
    routes = workdir / "platoon.rou.xml"
    routes.write_text(f'<routes>\n{vtype_xml(args)}  <route id="r" edges="{EDGE}"/>\n</routes>\n')
    return routes


# --------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------

def set_cc(api: Any, vid: str, key: str, value: str) -> None:
    """Plexe's setParameter("carFollowModel.<key>") (plexe_sumo_eclipse.py)."""
    api.vehicle.setParameter(vid, f"carFollowModel.{key}", value)


def add_platoon(api: Any, args: argparse.Namespace) -> list[str]:
    """Add every car at the common speed, then configure it as Plexe does.

    The parameters are set before insertion (as Plexe's examples do); SUMO
    inserts all cars at the end of the next step (MSNet::simulationStep).
    """
    ids = vehicle_ids(args.cars)
    for vid, x in zip(ids, start_positions(args)):
        api.vehicle.add(vid, "r", typeID="platoon", departLane="0",
                        departPos=repr(x), departSpeed=repr(args.speed))
    for i, vid in enumerate(ids):
        api.vehicle.setSpeedMode(vid, 0)
        api.vehicle.setLaneChangeMode(vid, 0)
        set_cc(api, vid, "ccds", repr(args.cc_desired_speed))
        set_cc(api, vid, "ccaht", repr(args.acc_headway))
        set_cc(api, vid, "ccca", "1" if args.v2v_accel == "commanded" else "0")
        if i == 0:
            set_cc(api, vid, "ccac", str(CONTROLLERS["acc"]))
            continue
        set_cc(api, vid, "ccac", str(CONTROLLERS[args.controller]))
        set_cc(api, vid, "ccaf", f"1:{LEADER}:{ids[i - 1]}")
    return ids


def read_row(api: Any, ids: Sequence[str]) -> list[float]:
    """x (lane position of the front bumper), v, a, u of every vehicle.

    u is Plexe's controllerAcceleration as `ccsa` reports it: ParBuffer
    prints it with std::stringstream's default 6 significant digits.
    """
    row: list[float] = []
    for vid in ids:
        ccsa = api.vehicle.getParameter(vid, "carFollowModel.ccsa").split(":")
        row += [api.vehicle.getLanePosition(vid), api.vehicle.getSpeed(vid),
                api.vehicle.getAcceleration(vid), float(ccsa[2])]
    return row


def header(ids: Sequence[str]) -> str:
    """step,time,leader.x,leader.v,leader.a,leader.u,car1.x,..."""
    cols = ["step", "time"] + [f"{vid}.{q}" for vid in ids for q in ("x", "v", "a", "u")]
    return ",".join(cols)


def wait_for_insertion(api: Any, ids: Sequence[str]) -> int:
    """One step inserts every car; returns SUMO's clock then (ms).

    All cars must enter in the same step, so that row 0 is everybody's
    inserted state (a car inserted later would meet cars that already moved).
    """
    api.simulationStep()
    missing = set(ids) - set(api.vehicle.getIDList())
    if missing:
        raise SystemExit(f"plexe_platoon: not inserted in the first step: {sorted(missing)}")
    return round(api.simulation.getTime() * 1000)


def run(api: Any, args: argparse.Namespace, profile: Sequence[Segment], out: Any) -> tuple[int, float]:
    """The stepping loop; returns (steps, seconds spent inside simulationStep).

    Row k is the state after k moves (row 0: as inserted); the leader's
    command for the move from row k to row k+1 is the profile at t_k.
    """
    ids = add_platoon(api, args)
    t0_ms = wait_for_insertion(api, ids)
    dt_ms = round(args.step_length * 1000)
    steps = round(args.duration * 1000) // dt_ms
    out.write(header(ids) + "\n")
    current: float | None = None
    stepping = 0.0
    for k in range(steps + 1):
        t_ms = k * dt_ms
        assert round(api.simulation.getTime() * 1000) == t0_ms + t_ms
        if len(api.vehicle.getIDList()) != len(ids):
            raise SystemExit(f"plexe_platoon: a car left the road at t={t_ms / 1000} s (collision or road end)")
        values = [repr(v) for v in read_row(api, ids)]
        out.write(f"{k},{repr(t_ms / 1000)}," + ",".join(values) + "\n")
        if k == steps:
            break
        a = accel_at(profile, t_ms)
        if a != current:
            set_cc(api, LEADER, "ccfa", f"1:{repr(a)}")
            current = a
        start = time.perf_counter()
        api.simulationStep()
        stepping += time.perf_counter() - start
    return steps, stepping


def sumo_args(home: Path, args: argparse.Namespace, net: Path, routes: Path) -> list[str]:
    """Headless SUMO, Euler update (the default), deterministic, quiet."""
    return [sumo_binary(home, "sumo"), "-n", str(net), "-r", str(routes),
            "--step-length", repr(args.step_length), "--begin", "0",
            "--seed", "1", "--no-step-log", "true", "--duration-log.disable", "true",
            "--collision.action", "warn", "--no-warnings", "true"]


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Command line; every default is Plexe's (CC_VehicleVariables.cpp, MSCFModel_CC.cpp)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--controller", choices=sorted(CONTROLLERS), default="cacc")
    p.add_argument("--cars", type=int, default=4, help="total, leader included")
    p.add_argument("--step-length", type=float, default=0.1)
    p.add_argument("--duration", type=float, default=120.0, help="seconds after insertion")
    p.add_argument("--profile", default="0:0,5:1.0,10:0,20:-2.0,24:0,40:0.5,50:0",
                   help='leader commanded acceleration "t0:a0,t1:a1,..." (s:m/s^2)')
    p.add_argument("--speed", type=float, default=25.0, help="common initial speed (m/s)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--backend", choices=("auto", "libsumo", "traci"), default="auto")
    p.add_argument("--v2v-accel", choices=("commanded", "actual"), default="commanded",
                   help="Plexe's ccca: V2V accelerations are u (default) or a")
    veh = p.add_argument_group("vehicle (vType)")
    veh.add_argument("--length", type=float, default=4.0)
    veh.add_argument("--accel", type=float, default=2.5)
    veh.add_argument("--decel", type=float, default=8.0)
    veh.add_argument("--max-speed", type=float, default=100.0)
    veh.add_argument("--tau", type=float, default=0.5, help="engine lag (tauEngine)")
    veh.add_argument("--speed-limit", type=float, default=100.0)
    ctl = p.add_argument_group("controllers (Plexe defaults)")
    ctl.add_argument("--cc-desired-speed", type=float, default=50.0, help="ccds (ACC's CC part)")
    ctl.add_argument("--cc-accel", type=float, default=1.5)
    ctl.add_argument("--cc-decel", type=float, default=1.5)
    ctl.add_argument("--acc-headway", type=float, default=1.5, help="ccaht")
    ctl.add_argument("--acc-lambda", type=float, default=0.1)
    ctl.add_argument("--cacc-c1", type=float, default=0.5)
    ctl.add_argument("--cacc-xi", type=float, default=1.0)
    ctl.add_argument("--cacc-omega-n", type=float, default=0.2)
    ctl.add_argument("--cacc-spacing", type=float, default=5.0)
    ctl.add_argument("--ploeg-h", type=float, default=0.5)
    ctl.add_argument("--ploeg-kp", type=float, default=0.2)
    ctl.add_argument("--ploeg-kd", type=float, default=0.7)
    ctl.add_argument("--flatbed-ka", type=float, default=2.4)
    ctl.add_argument("--flatbed-kv", type=float, default=0.6)
    ctl.add_argument("--flatbed-kp", type=float, default=12.0)
    ctl.add_argument("--flatbed-h", type=float, default=4.0)
    ctl.add_argument("--flatbed-d", type=float, default=5.0)
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Build the road, run SUMO, write the CSV, print timing."""
    args = parse_args(argv)
    profile = parse_profile(args.profile)
    home = find_sumo_home()
    api, backend = load_backend(args.backend)
    with tempfile.TemporaryDirectory(prefix="plexe_platoon_") as tmp:
        work = Path(tmp)
        xs = start_positions(args)
        net = write_network(home, work, road_length(args, profile, xs[0]), args.speed_limit)
        routes = write_routes(args, work)
        api.start(sumo_args(home, args, net, routes))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        try:
            release = api.getVersion()[1]
            with args.out.open("w") as out:
                wall = time.perf_counter()
                steps, stepping = run(api, args, profile, out)
                wall = time.perf_counter() - wall
        finally:
            api.close()
    print(f"plexe_platoon: {release} via {backend}, SUMO_HOME={home}")
    print(f"plexe_platoon: {args.controller}, {args.cars} cars, dt {args.step_length} s, "
          f"{steps} steps -> {args.out}")
    print(f"plexe_platoon: wall {wall:.3f} s ({steps / wall:.0f} steps/s with the reads); "
          f"simulationStep {stepping:.3f} s ({steps / stepping:.0f} steps/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
