"""Every command with an output folder checks it before any work and never leaves a stale marker.

The marker of a complete run is `summary.json`, written last; a run that starts in a folder
removes an earlier run's marker at once, so it cannot vouch for files this run may not finish.
"""

import pytest

from qsam_jax.cli import _files

# Each command with --out DIR, with arguments it would otherwise accept (none of them gets far).
FOLDER_COMMANDS = {
    "demo": ("demo",),
    "map": ("map", "SPEC"),
    "optimize": ("optimize", "SPEC"),
    "simulate trim": ("simulate", "trim", "Bell206B", "--airspeed-kt", "70", "--gamma-deg", "0"),
    "simulate maneuver": ("simulate", "maneuver", "slow-deceleration"),
}


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text('aircraft = "AH-1"\nnot_a_table_we_know = 1\n')  # refused by the spec check
    return path


def _argv(name, spec):
    return [str(spec) if a == "SPEC" else a for a in FOLDER_COMMANDS[name]]


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a command starts real work (it must have refused the folder first)."""

    def refuse(*_, **__):
        raise AssertionError("work started before the output folder was checked")

    for target in ("qsam_jax.cli._map.read_map_spec", "qsam_jax.cli._optimize.read_spec", "qsam_jax.aircraft.load"):
        monkeypatch.setattr(target, refuse)


@pytest.mark.parametrize("name", FOLDER_COMMANDS)
def test_an_out_that_names_a_file_is_refused_in_one_line(run_qsam, tmp_path, spec, name):
    existing = tmp_path / "results.txt"
    existing.write_text("keep me")
    code, out, err = run_qsam(*_argv(name, spec), "--out", existing)
    assert code == 2 and out == ""
    assert "--out" in err and "is a file, not a folder" in err and len(err.strip().splitlines()) == 1
    assert existing.read_text() == "keep me"


@pytest.mark.parametrize("name", FOLDER_COMMANDS)
def test_an_out_that_cannot_be_made_is_refused_before_any_work(run_qsam, tmp_path, spec, no_work, name):
    (tmp_path / "a_file").write_text("")
    code, out, err = run_qsam(*_argv(name, spec), "--out", tmp_path / "a_file" / "below")  # a folder in a file
    assert code == 1 and out == ""
    assert err.startswith("qsam: error: --out") and "cannot be written" in err and len(err.strip().splitlines()) == 1


def test_a_refused_run_removes_an_earlier_runs_summary(run_qsam, tmp_path, spec):
    out = tmp_path / "out"
    out.mkdir()
    (out / _files.SUMMARY).write_text("{}")  # an earlier, complete run
    (out / "sel_map.nc").write_text("")  # and its files, which stay
    code, _, err = run_qsam("map", spec, "--out", out)
    assert code == 2 and "not_a_table_we_know" in err
    assert sorted(p.name for p in out.iterdir()) == ["sel_map.nc"]


def test_a_refused_run_leaves_no_folder_it_made(run_qsam, tmp_path, spec):
    code, _, _ = run_qsam("map", spec, "--out", tmp_path / "new" / "deeper")
    assert code == 2 and not (tmp_path / "new").exists()


def test_start_run_makes_missing_folders_and_leaves_no_probe(tmp_path):
    made = _files.start_run(tmp_path / "new" / "deeper")
    assert made == [tmp_path / "new", tmp_path / "new" / "deeper"]
    assert list((tmp_path / "new" / "deeper").iterdir()) == []
