"""Dask grids on a two-process LocalCluster, equal cell by cell to the CLI's answers."""

import os

import pytest

import platoon

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
from platoon import dse  # noqa: E402

SPEED = "paper/speed-plus-permanent"
MAP = {"gains.wn": "0.1:0.5:0.1", "attack1.attack_time": [10, 20]}
MAP_ARGS = ["--vary", "gains.wn=0.1:0.5:0.1", "--vary", "attack1.attack_time=10,20"]


def test_a_threshold_map_equals_the_cli_map_cell_by_cell(dask_client, cli_json):
    assert len(dask_client.scheduler_info()["workers"]) == 2
    df = dse.grid(platoon.Scenario.load(SPEED), MAP, client=dask_client, chunk_size=3)
    rows = cli_json("threshold", SPEED, *MAP_ARGS)
    assert len(df) == len(rows) == 10
    for (_, cell), row in zip(df.iterrows(), rows):
        assert [cell["gains.wn"], cell["attack1.attack_time"]] == row["values"]
        assert cell["outcome"] == row["outcome"]
        assert (cell["safe"], cell["unsafe"]) == (row["safe"], row["unsafe"])
        c = row["counterexample"]
        assert cell["time_after_attack"] == c["after_attack"]
        assert (platoon_vehicle(cell["front"]), platoon_vehicle(cell["rear"])) == (c["vehicles"]["front"], c["vehicles"]["rear"])
        assert cell["error"] is None
    assert df["safe"].iloc[2] == 5.882358551025391  # wn = 0.2, the paper's cell


def platoon_vehicle(i):
    return "leader" if i == 0 else f"car{int(i)}"


@pytest.mark.parametrize("value_first,threads", [(True, 1), (False, 1), (False, 2)])
def test_a_simulate_grid_is_the_cli_sweep(dask_client, cli_json, value_first, threads):
    # Values varying fastest are batched 4 runs at a time; gains varying fastest are not.
    axes = [("attack1.value", "0:20:2"), ("gains.wn", "0.2,0.3")]
    if not value_first:
        axes.reverse()
    df = dse.grid(platoon.Scenario.load(SPEED), dict(axes), task="simulate", client=dask_client, threads=threads)
    rows = cli_json("sweep", SPEED, *[a for k, v in axes for a in ("--vary", f"{k}={v}")])
    assert len(df) == len(rows) == 22
    for (_, cell), row in zip(df.iterrows(), rows):
        for k, v in row.items():
            got = cell[k]
            if isinstance(v, list):
                assert list(got) == v, k
            elif v is None:
                assert got is None or pd.isna(got), k
            else:
                assert got == v, k


def test_a_verify_grid_gives_the_cli_verdicts(dask_client, cli_json):
    values = ["[0, 5]", "[5, 6]", "[6, 7]"]
    # Intervals are scenario values, not numbers: vary the start over one box each.
    s = platoon.Scenario.load(SPEED)
    df = pd.concat(
        [dse.grid(s.with_set({"attack1.value": v}), {"attack1.attack_time": [10, 30]}, task="verify", client=dask_client) for v in values],
        ignore_index=True,
    )
    want = []
    for v in values:
        for t in (10, 30):
            doc = cli_json("verify", SPEED, "--set", f"attack1.value={v}", "--set", f"attack1.attack_time={t}")
            want.append((doc["outcome"], doc["results"][0]["margin"]))
    assert [(o, None if pd.isna(m) else m) for o, m in zip(df["outcome"], df["margin"])] == want
    assert want[0][0] == "PROVED" and want[-1][0] in ("REFUTED", "UNKNOWN")


def test_failing_cells_are_rows_with_their_error(dask_client, cli):
    periodic = "paper/speed-plus-periodic"
    df = dse.grid(platoon.Scenario.load(periodic), {"attack1.period": [-1, 1.5]}, task="simulate", client=dask_client)
    assert list(df["error_kind"].fillna("")) == ["ScenarioError", ""]
    code, _, err = cli("simulate", periodic, "--set", "attack1.period=-1")
    assert code == 2 and err.strip() == "error: " + df["error"].iloc[0]
    assert bool(df["collision"].iloc[1]) is True


def test_bad_grid_arguments_raise_before_any_task():
    s = platoon.Scenario.load(SPEED)
    with pytest.raises(platoon.InputError, match="task `optimise`"):
        dse.grid(s, MAP, task="optimise", client=object())
    with pytest.raises(platoon.InputError, match="unknown field `epsilon`"):
        dse.grid(s, MAP, client=object(), epsilon=1e-3)
    with pytest.raises(platoon.InputError, match="STEP must be > 0"):
        dse.grid(s, {"gains.wn": "0:1:0"}, client=object())


def test_out_writes_a_parquet_file_per_chunk_and_a_rerun_skips_them(dask_client, tmp_path):
    s = platoon.Scenario.load(SPEED)
    first = dse.grid(s, MAP, client=dask_client, out=str(tmp_path), chunk_size=4)
    files = sorted(os.listdir(tmp_path))
    assert len(files) == 3 and all(f.endswith(".parquet") for f in files)
    # Mark one chunk's file: a rerun must read it back, not recompute it.
    marked = tmp_path / files[1]
    chunk = pd.read_parquet(marked)
    chunk["outcome"] = "from-the-file"
    chunk.to_parquet(marked, index=False)
    os.remove(tmp_path / files[2])
    again = dse.grid(s, MAP, client=dask_client, out=str(tmp_path), chunk_size=4)
    assert list(again["outcome"]) == ["certified"] * 4 + ["from-the-file"] * 4 + ["certified"] * 2
    assert again["safe"].equals(first["safe"])
    assert sorted(os.listdir(tmp_path)) == files
    # Another grid into the same folder does not reuse these files.
    other = dse.grid(s, {"gains.wn": [0.2], "attack1.attack_time": [10]}, client=dask_client, out=str(tmp_path))
    assert list(other["outcome"]) == ["certified"] and len(os.listdir(tmp_path)) == 4


def test_without_a_client_a_local_cluster_runs_the_grid():
    df = dse.grid(platoon.Scenario.load(SPEED), {"attack1.value": [1, 20]}, task="simulate")
    assert list(df["collision"]) == [False, True]
