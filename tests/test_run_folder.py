from pathlib import Path

import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import portable_path
from srnn_drake.run_folder import check_output_folder


def test_paths_in_recorded_commands_are_relative_to_where_they_ran(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert portable_path(tmp_path / "runs" / "kin-e1") == "runs/kin-e1"
    assert portable_path("runs/kin-e1") == "runs/kin-e1"
    assert portable_path(str(tmp_path)) == "."
    # Outside the folder it ran from, a path stays as given.
    outside = tmp_path.parent / "elsewhere"
    assert portable_path(outside) == str(outside)
    # Relative to another folder, e.g. the repository.
    assert portable_path(tmp_path / "a" / "b", start=tmp_path / "a") == "b"


def test_output_folder_rules(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text("{}")
    check_output_folder(run)  # library callers (sweep resume) replace an earlier run
    with pytest.raises(ConfigError, match="holds an earlier run; pass --force"):
        check_output_folder(run, replace=False)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("keep")
    for replace in (True, False):
        with pytest.raises(ConfigError, match="is not a run folder"):
            check_output_folder(tmp_path / "other", replace=replace)
    check_output_folder(tmp_path / "new" / "deeper", replace=False)
    with pytest.raises(ConfigError, match="cannot be created"):
        check_output_folder(tmp_path / "other" / "notes.txt" / "run")
    assert not Path(tmp_path / "new").exists()
