"""simulate and sweep: the same numbers as the CLI's, traces as numpy views."""

import csv
import io
import subprocess
import sys

import pytest

import platoon
from conftest import without

SPEED = "paper/speed-plus-permanent"


def test_the_issue_one_liner_prints_the_cli_collision(cli):
    line = "import platoon; r = platoon.simulate(platoon.Scenario.load('paper/speed-plus-permanent')); print(r.summary)"
    out = subprocess.run([sys.executable, "-c", line], capture_output=True, text=True, check=True, cwd="/").stdout
    _, cli_out, _ = cli("simulate", SPEED)
    collision = [l for l in cli_out.splitlines() if l.startswith("collision")]
    assert collision == ["collision  YES at t = 18.2 s (step 182), 8.2 s after the attack started: car1 hit leader (gap -0.1698 m)"]
    assert collision[0] in out.splitlines()
    assert out == cli_out


def test_the_summary_is_the_cli_json_summary(cli_json):
    r = platoon.simulate(platoon.Scenario.load(SPEED))
    doc = cli_json("simulate", SPEED)
    assert r.document.to_dict() == doc
    assert r.summary.collision_text == "car1 hit leader"
    c = r.collision
    assert (c.front, c.rear, c.step, c.time, c.after_attack) == (0, 1, 182, 18.2, 8.2)
    assert c.gap == pytest.approx(-0.16976379936238573, abs=0)
    assert [g.gap for g in r.summary.min_gaps] == [g["gap"] for g in doc["summary"]["min_gaps"]]
    assert r.summary.broken is True and r.summary.broken_cars == [1]


def test_the_trace_is_the_cli_csv(tmp_path, cli):
    np = pytest.importorskip("numpy")
    r = platoon.simulate(platoon.Scenario.load(SPEED))
    f = tmp_path / "t.csv"
    code, _, _ = cli("simulate", SPEED, "--csv", f)
    assert code == 10
    rows = list(csv.reader(io.StringIO(f.read_text())))
    assert r.columns == rows[0]
    a = r.to_numpy()
    assert a.shape == (1001, 18) == (len(rows) - 1, len(rows[0]))
    assert np.array_equal(a, np.array([[float(x) for x in row] for row in rows[1:]]))
    assert a[-1, 0] == 100.0
    assert not a.flags.writeable and a is r.to_numpy()
    assert r.column("gap.car1").min() < 0
    with pytest.raises(KeyError, match="gap.car9"):
        r.column("gap.car9")


def test_to_pandas_and_to_polars():
    pd = pytest.importorskip("pandas")
    r = platoon.simulate(platoon.Scenario.load(SPEED))
    df = r.to_pandas()
    assert list(df.columns) == r.columns and len(df) == 1001
    assert df["time"].iloc[182] == pytest.approx(18.2)
    try:
        import polars  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError):
            r.to_polars()
    else:
        assert r.to_polars().shape == (1001, 18)


def test_properties_are_evaluated_as_the_cli_does(cli_json):
    s = platoon.Scenario.load(SPEED)
    r = platoon.simulate(s, properties=["no-collision", "always gap.car2 > 6"])
    doc = cli_json("simulate", SPEED, "--property", "no-collision", "--property", "always gap.car2 > 6")
    assert [p.to_dict() for p in r.properties] == doc["properties"]
    assert [p.satisfied for p in r.properties] == [False, False]
    assert r.properties[0].decided_at == 18.2


def test_a_bad_property_is_a_property_error():
    with pytest.raises(platoon.PropertyError) as e:
        platoon.simulate(platoon.Scenario.load(SPEED), properties="always gap.car9 > 0")
    assert e.value.formula == "always gap.car9 > 0"
    assert e.value.column == 8


def test_an_uncertain_parameter_is_a_sim_error(cli):
    s = platoon.Scenario.load(SPEED).with_set({"attack1.value": "[0, 5]"})
    with pytest.raises(platoon.SimError) as e:
        platoon.simulate(s)
    assert "attack1.value is uncertain ([0, 5])" in str(e.value)
    assert e.value.help.startswith("give a number")
    code, _, err = cli("simulate", SPEED, "--set", "attack1.value=[0, 5]")
    assert code == 2 and err.strip() == "error: " + str(e.value)


def test_plot_draws_positions_speeds_and_gaps():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    r = platoon.simulate(platoon.Scenario.load(SPEED))
    fig = r.plot()
    axes = fig.get_axes()
    assert [a.get_ylabel() for a in axes] == ["x", "v", "gap"]
    assert len(axes[2].get_lines()) == 3 + 1  # three gaps and the collision line
    assert "car1 hit leader at t = 18.2 s" in axes[0].get_title()
    assert r.svg().lstrip().startswith("<svg")


def test_a_sweep_is_the_cli_sweep(cli_json):
    s = platoon.Scenario.load(SPEED)
    r = platoon.sweep(s, {"attack1.value": "0:20:0.5", "attack1.attack_time": [10, 30]})
    doc = cli_json("sweep", SPEED, "--vary", "attack1.value=0:20:0.5", "--vary", "attack1.attack_time=10,30")
    assert len(r) == 82
    assert [row.to_dict() for row in r.rows] == doc
    assert r.keys == ["attack1.value", "attack1.attack_time"]
    first = next(row for row in r.rows if row.collision)
    assert first["attack1.value"] == 6.0 and first.pair == "car1 hit leader"
    df = r.to_pandas()
    assert df.shape == (82, 14)


def test_a_sweep_takes_lists_ranges_and_arrays_alike():
    np = pytest.importorskip("numpy")
    s = platoon.Scenario.load(SPEED)
    a = platoon.sweep(s, {"attack1.value": "0:4:1"}).rows
    b = platoon.sweep(s, {"attack1.value": range(5)}).rows
    c = platoon.sweep(s, {"attack1.value": np.arange(5.0)}).rows
    assert a == b == c
    assert [r.min_gap for r in a][0] == 6.0


def test_bad_vary_arguments_raise():
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.InputError, match="STEP must be > 0"):
        platoon.sweep(s, {"attack1.value": "0:4:0"})
    with pytest.raises(platoon.InputError, match="nothing to vary"):
        platoon.sweep(s, {})
    with pytest.raises(platoon.ScenarioError) as e:
        platoon.sweep(s, {"attack1.valu": [1, 2]})
    assert e.value.key == "attack1.valu"
