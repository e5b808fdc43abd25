"""Scenario loading: bundled names, files, strings, overrides, and the located errors."""

import pathlib
import pickle

import pytest

import platoon

SPEED = "paper/speed-plus-permanent"


def test_a_bundled_scenario_loads_with_its_fields():
    s = platoon.Scenario.load(SPEED)
    assert s.source == "bundled:paper/speed-plus-permanent"
    assert s.name == "paper-speed-plus-permanent"
    assert (s.h, s.steps, s.horizon) == (0.1, 1000, 100.0)
    assert s.attacks == ["attack1"]
    assert s.cars == 3
    assert s.sets == []
    assert "master jacobi" in s.semantics
    assert s.text == platoon.spec_text(SPEED)


def test_specs_lists_every_bundled_scenario(cli):
    names = [n for n, _ in platoon.specs()]
    assert len(names) == len(set(names)) >= 21
    assert "paper/nominal" in names and SPEED in names and "plexe/ploeg" in names
    code, out, _ = cli("specs")
    assert code == 0
    assert [line.split()[0] for line in out.splitlines()] == names
    desc = dict(platoon.specs())[SPEED]
    assert desc.startswith("Paper Section 4") and desc in out


def test_a_file_loads_by_str_and_by_path(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(platoon.spec_text("paper/nominal"))
    for arg in (str(f), f):
        s = platoon.Scenario.load(arg)
        assert s.source == str(f)
        assert s.attacks == []


def test_from_toml_names_its_source():
    s = platoon.Scenario.from_toml(platoon.spec_text(SPEED), name="mine.toml")
    assert s.source == "mine.toml"
    assert s.steps == 1000


def test_with_set_returns_a_new_scenario_and_keeps_the_old():
    s = platoon.Scenario.load(SPEED)
    t = s.with_set({"attack1.value": 3.0, "attack1.attack_time": 20, "attack1.kind": "periodic", "attack1.period": 1.5})
    assert s.sets == []
    assert t.sets == [("attack1.value", "3"), ("attack1.attack_time", "20"), ("attack1.kind", "periodic"), ("attack1.period", "1.5")]
    assert platoon.simulate(t).summary.collision is None
    assert platoon.simulate(s).summary.collision is not None


def test_a_scenario_pickles_with_its_overrides():
    s = platoon.Scenario.load(SPEED).with_set({"attack1.value": 3})
    u = pickle.loads(pickle.dumps(s))
    assert (u.source, u.sets, u.text) == (s.source, s.sets, s.text)
    assert repr(u) == 'Scenario("bundled:paper/speed-plus-permanent", set={attack1.value=3})'


def test_bad_toml_gives_the_line_and_column_and_the_cli_message(tmp_path, cli):
    f = tmp_path / "bad.toml"
    f.write_text('name = "x"\n\n[leader\n')
    with pytest.raises(platoon.ScenarioError) as e:
        platoon.Scenario.load(f)
    assert (e.value.file, e.value.line, e.value.column) == (str(f), 3, 8)
    assert e.value.key is None
    code, _, err = cli("simulate", f)
    assert code == 2
    assert err.strip() == "error: " + str(e.value)


def test_a_bad_field_value_names_the_field_and_line(tmp_path, cli):
    lines = platoon.spec_text(SPEED).splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("h ="))
    lines[i] = 'h = "fast"'
    f = tmp_path / "h.toml"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(platoon.ScenarioError) as e:
        platoon.Scenario.load(f)
    assert e.value.line == i + 1
    code, _, err = cli("simulate", f)
    assert code == 2 and err.strip() == "error: " + str(e.value)


def test_an_unknown_bundled_name_suggests_the_close_one(cli):
    with pytest.raises(platoon.ScenarioError) as e:
        platoon.Scenario.load("paper/speed-plus-permanen")
    assert e.value.help == "did you mean the bundled scenario `paper/speed-plus-permanent`?"
    assert e.value.line is None
    code, _, err = cli("simulate", "paper/speed-plus-permanen")
    assert code == 2 and err.strip() == "error: " + str(e.value)
    with pytest.raises(platoon.ScenarioError, match="spec_text|no bundled scenario"):
        platoon.spec_text("nope")


def test_a_directory_is_not_a_scenario(tmp_path):
    with pytest.raises(platoon.ScenarioError, match="is a directory"):
        platoon.Scenario.load(tmp_path)


def test_a_bad_set_key_names_the_key_and_suggests_the_field(cli):
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.ScenarioError) as e:
        s.with_set({"attack1.valu": 3})
    assert e.value.key == "attack1.valu"
    assert e.value.help == "did you mean `value`?"
    assert e.value.line is None
    code, _, err = cli("simulate", SPEED, "--set", "attack1.valu=3")
    assert code == 2 and err.strip() == "error: " + str(e.value)
    assert isinstance(e.value, ValueError) and isinstance(e.value, platoon.PlatoonError)


def test_a_set_value_of_the_wrong_type_is_refused():
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.ScenarioError) as e:
        s.with_set({"attack1.kind": 3})
    assert e.value.key == "attack1.kind"
    with pytest.raises(TypeError):
        s.with_set({"attack1.value": [1, 2]})
