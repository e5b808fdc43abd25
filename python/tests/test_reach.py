"""verify, threshold and paper: the CLI's JSON documents, from Python."""

import pytest

import platoon
from conftest import without

SPEED = "paper/speed-plus-permanent"


def test_verify_proves_a_box_as_the_cli(cli_json):
    s = platoon.Scenario.load(SPEED).with_set({"attack1.value": "[0, 5]"})
    r = platoon.verify(s)
    doc = cli_json("verify", SPEED, "--set", "attack1.value=[0, 5]")
    assert without(r.to_dict()) == without(doc)
    assert r.outcome == "PROVED" and r.exit_code == 0
    assert r["box"].parameters[0].to_dict() == {"name": "attack1.value", "lo": 0.0, "hi": 5.0}
    assert r.results[0].margin == pytest.approx(2.205950902837864, abs=0)


def test_verify_refutes_with_a_counterexample_and_its_trace(cli_json):
    r = platoon.verify(platoon.Scenario.load(SPEED))
    doc = cli_json("verify", SPEED)
    assert without(r.to_dict()) == without(doc)
    c = r.results[0].counterexample
    assert r.outcome == "REFUTED" and c.involved == "car1 hit leader"
    assert (c.step, c.time, c.after_attack) == (182, 18.2, 8.2)
    t = c.trace
    assert t.rows == 1001 and t.column("gap.car1")[182] == c.value < 0
    assert c.replay == "simulate(scenario)"
    b = platoon.threshold(platoon.Scenario.load(SPEED)).counterexample
    assert b.replay == 'simulate(scenario.with_set({"attack1.value": 5.88260855102539}))'


def test_verify_with_intervals_and_a_split_budget(cli_json):
    s = platoon.Scenario.load(SPEED).with_set({"attack1.value": "[0, 5]"})
    r = platoon.verify(s, domain="interval", max_splits=2)
    doc = cli_json("verify", SPEED, "--set", "attack1.value=[0, 5]", "--domain", "interval", "--max-splits", "2")
    assert without(r.to_dict()) == without(doc)
    assert r.domain == "interval" and r.outcome == doc["outcome"]


def test_verify_refuses_bad_options():
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.InputError, match="domain `octagon`"):
        platoon.verify(s, domain="octagon")
    with pytest.raises(platoon.InputError, match="timeout -1"):
        platoon.verify(s, timeout=-1)
    with pytest.raises(platoon.PropertyError):
        platoon.verify(s, properties="no-colision")


def test_threshold_is_the_cli_threshold(cli_json):
    r = platoon.threshold(platoon.Scenario.load(SPEED))
    doc = cli_json("threshold", SPEED)
    assert without(r.to_dict()) == without(doc)
    assert r.outcome == "certified"
    assert (r.safe, r["unsafe"]) == (5.882358551025391, 5.88260855102539)
    assert r.counterexample.trace.column("gap.car1").min() < 0


def test_threshold_options_as_the_cli(cli_json):
    s = platoon.Scenario.load("paper/position-minus-permanent")
    r = platoon.threshold(s, direction="down", eps=1e-2, max=60)
    doc = cli_json("threshold", "paper/position-minus-permanent", "--direction", "down", "--eps", "1e-2", "--max", "60")
    assert without(r.to_dict()) == without(doc)
    assert r.direction == "down" and r.max == 60


def test_threshold_refuses_bad_options():
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.InputError) as e:
        platoon.threshold(s, attack="attack2")
    assert e.value.help == "did you mean `attack1`?"
    with pytest.raises(platoon.InputError, match="the smallest accepted is 7.11e-13"):
        platoon.threshold(s, eps=1e-15)
    with pytest.raises(platoon.InputError, match="direction `sideways`"):
        platoon.threshold(s, direction="sideways")
    with pytest.raises(platoon.InputError, match="the scenario has no \\[\\[attack\\]\\]"):
        platoon.threshold(platoon.Scenario.load("paper/nominal"))


def test_worst_is_the_cli_worst(cli_json):
    s = platoon.Scenario.load("detectors/each-step-radar")
    r = platoon.worst(s)
    doc = cli_json("worst", "detectors/each-step-radar")
    assert without(r.to_dict()) == without(doc)
    assert r.outcome == "certified" and r.upper - r.lower <= 1e-3
    assert -23.7975 < r.lower < r.upper < -23.7968
    assert r.witness.trace.column("gap.car2").min() == pytest.approx(r.upper, abs=1e-9)


def test_stealthy_worst_as_the_cli(cli_json):
    s = platoon.Scenario.load("detectors/each-step-radar")
    r = platoon.worst(s, stealthy=True, eps=1e-2)
    doc = cli_json("worst", "detectors/each-step-radar", "--stealthy", "--eps", "1e-2")
    assert without(r.to_dict()) == without(doc)
    assert r.stealthy and r.lower > 5


def test_worst_refuses_bad_options():
    s = platoon.Scenario.load("detectors/each-step-radar")
    with pytest.raises(platoon.InputError, match="eps -1"):
        platoon.worst(s, eps=-1)
    with pytest.raises(platoon.InputError, match="domain `zonotope`"):
        platoon.worst(s, domain="zonotope")
    with pytest.raises(platoon.InputError, match="stealthy: scenario `paper-nominal` has no detector"):
        platoon.worst(platoon.Scenario.load("paper/nominal"), stealthy=True)


def test_paper_is_paper_json(cli_json):
    cells = platoon.paper()
    doc = cli_json("paper", "--out", "/tmp/platoon-pytest-paper", "--force")
    assert [c.to_dict() for c in cells] == doc
    first = cells[0]
    assert (first.signal, first.sign, first.kind, first.collision) == ("speed", "plus", "permanent", True)
    assert first.threshold.to_dict() == {"safe": 5.882358551025391, "unsafe": 5.88260855102539}
    with pytest.raises(platoon.InputError, match="semantics `maestro`"):
        platoon.paper(semantics="maestro")


def test_stealthy_verify_and_tolerance_tuning_as_the_cli(cli_json):
    s = platoon.Scenario.load("detectors/each-step-radar")
    r = platoon.verify(s, stealthy=True)
    doc = cli_json("verify", "detectors/each-step-radar", "--stealthy")
    assert without(r.to_dict()) == without(doc)
    assert r.outcome == "PROVED" and r.results[0].property == "no-collision (stealthy)"
    assert platoon.verify(s).outcome == "REFUTED"
    t = platoon.threshold(s, stealthy=True, tolerance="radar", max=40)
    tdoc = cli_json(
        "threshold", "detectors/each-step-radar", "--stealthy", "--tolerance", "radar", "--max", "40"
    )
    assert without(t.to_dict()) == without(tdoc)
    assert 6.5 < t.safe < 6.52 and t["unsafe"] == 20.0
    with pytest.raises(platoon.PlatoonError, match="no detector"):
        platoon.verify(platoon.Scenario.load(SPEED), stealthy=True)


def test_gain_threshold_as_the_cli(cli_json):
    s = platoon.Scenario.load("plexe/ploeg-gain-margin")
    r = platoon.threshold(s, gain="car2.controller.headway", max=0.3)
    doc = cli_json(
        "threshold", "plexe/ploeg-gain-margin", "--gain", "car2.controller.headway", "--max", "0.3"
    )
    assert without(r.to_dict()) == without(doc)
    assert r.outcome == "certified" and r["from"] == 0.5 and r.direction == "down"
    assert 0.3645 < r.safe < 0.365 and r["unsafe"] < r.safe
    with pytest.raises(platoon.InputError, match="needs max"):
        platoon.threshold(s, gain="car2.controller.kd")
    with pytest.raises(platoon.InputError, match="has no gain `C1`"):
        platoon.threshold(s, gain="car2.controller.C1", max=1.0)
