"""Every scenario error names its field by path; durations are whole segments and bounded."""

import dataclasses as dc
import difflib
import json
import string
import typing

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import srnn_drake.run
import srnn_drake.station.harness
from srnn_drake.cli import main
from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import MOVED_KEYS, Scenario, apply_overrides, load_scenario


def leaves(schema=Scenario, tokens=()):
    """(tokens, type) of every scalar field reachable from ``schema``; a token is a
    field name or a list index (0)."""
    out = []
    for name, hint in typing.get_type_hints(schema).items():
        out += _leaves(hint, tokens + (name,))
    return out


def _leaves(hint, tokens):
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:
        return _leaves(next(a for a in args if a is not type(None)), tokens)
    if origin is list:
        return _leaves(args[0], tokens + (0,))
    if dc.is_dataclass(hint):
        return leaves(hint, tokens)
    return [(tokens, hint)]


def nested(tokens, value):
    """The YAML data that puts ``value`` at ``tokens``."""
    for token in reversed(tokens):
        value = [value] if token == 0 else {token: value}
    return value


def dotted(tokens):
    return "".join("[0]" if t == 0 else f".{t}" for t in tokens).lstrip(".")


def owner(tokens):
    """The dataclass whose field is ``tokens[-1]``."""
    schema = Scenario
    for token in tokens[:-1]:
        if token == 0:
            continue
        hint = typing.get_type_hints(schema)[token]
        while typing.get_origin(hint) in (list, typing.Union):
            hint = next(a for a in typing.get_args(hint) if a is not type(None))
        schema = hint
    return schema


LEAVES = leaves()
NUMBERS = [leaf for leaf in LEAVES if leaf[1] is float]


def error_of(data) -> str:
    with pytest.raises(ConfigError) as info:
        apply_overrides(Scenario(), [json.dumps(data)])
    return str(info.value)


@settings(max_examples=60, deadline=None)
@given(leaf=st.sampled_from(LEAVES), at=st.integers(0, 40),
       char=st.sampled_from(string.ascii_lowercase))
def test_a_misspelt_field_is_named_by_its_path_with_the_closest_field(leaf, at, char):
    tokens = leaf[0]
    while tokens[-1] == 0:  # a list of numbers: misspell the list's own field
        tokens = tokens[:-1]
    name = tokens[-1]
    typo = name[:at] + char + name[at:]
    fields = [f.name for f in dc.fields(owner(tokens))]
    if typo in fields or typo in MOVED_KEYS or typo.split(".")[-1] in ("min_lead", "tick",
                                                                         "time_step"):
        return
    message = error_of(nested(tokens[:-1] + (typo,), 1))
    path = dotted(tokens[:-1] + (typo,))
    assert f": {path}: unknown field; did you mean " in message, message
    suggested = message.rsplit("did you mean ", 1)[1].rstrip("?")
    ratio = difflib.SequenceMatcher(None, typo, name).ratio()
    assert suggested in fields
    assert difflib.SequenceMatcher(None, typo, suggested).ratio() >= ratio


@settings(max_examples=60, deadline=None)
@given(leaf=st.sampled_from(NUMBERS), text=st.text(string.ascii_letters, min_size=1,
                                                   max_size=8))
def test_a_word_where_a_number_belongs_is_named_by_its_path(leaf, text):
    try:
        float(text)
        return  # "nan", "inf", "infinity": numbers to the loader too
    except ValueError:
        pass
    message = error_of(nested(leaf[0], text))
    assert message.endswith(f": {dotted(leaf[0])}: expected a number, got {text!r}"), message


@pytest.mark.parametrize("text, message", [
    ("obstacles:\n  - {centre: [0.0, 0.5], radius: 0.1}\n",
     "obstacles[0].centre: unknown field; did you mean center?"),
    ('simulation_duration: "eight"\n',
     "simulation_duration: expected a number, got 'eight'"),
    ("simulation_durration: 8\nrandom_seed: 0\nvia_points: [[0.5, 0.5]]\n",
     "simulation_durration: unknown field; did you mean simulation_duration?"),
    ("learner: {replays: 1.5}\n", "learner.replays: expected an integer, got 1.5"),
    ("learner: {enabled: 1}\n", "learner.enabled: expected true or false, got 1"),
    ("station: [1, 2]\n", "station: expected a mapping of the fields of StationConfig"),
])
def test_bad_fields_of_a_one_scenario_file_are_one_line_with_their_path(
        tmp_path, capsys, text, message):
    (tmp_path / "one.yaml").write_text(text)
    out = tmp_path / "run"
    assert main(["run", "--backend", "kinematic", "--scenario-file",
                 str(tmp_path / "one.yaml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("srnn-drake: error: scenario ")
    assert message in err
    assert not out.exists()


def test_what_the_typed_loader_accepts_still_loads():
    text = ("{simulation_duration: '8', random_seed: '3', via_tolerance: 1, "
            "learner: {enabled: yes}, via_timeout: null}")
    scenario = apply_overrides(Scenario(), [text])
    assert scenario.simulation_duration == 8.0 and scenario.random_seed == 3
    assert scenario.learner.enabled is True and scenario.via_timeout is None
    for name in ("e1", "e3_timeline", "crowd_gap"):
        load_scenario(scenario_name=name)


def test_a_duration_that_is_not_whole_segments_is_rounded_with_a_notice(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--backend", "kinematic", "--duration", "2.0", "--quiet",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert ("srnn-drake: --duration 2 s is not a whole number of 0.8 s segments; running 2 "
            "segments = 1.6 s") in err
    assert load_scenario(filename=str(out / "scenario.yaml")).simulation_duration == 1.6
    assert json.loads((out / "summary.json").read_text())["sim_time_s"] == 1.6


@pytest.mark.parametrize("duration", ["1e12", "100001", "inf"])
def test_absurd_durations_are_refused_with_the_allowed_range(tmp_path, monkeypatch, capsys,
                                                            duration):
    monkeypatch.setattr(srnn_drake.run, "run_backend", pytest.fail)  # must not start
    assert main(["run", "--duration", duration, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("srnn-drake: error: simulation_duration must be > 0 s and at most "
                          "100000 s, got ")
    with pytest.raises(ConfigError, match="at most 100000 s"):
        load_scenario(scenario_name="e1", scenario_text=f"{{simulation_duration: {duration}}}")


def test_live_checks_the_scenario_before_meshcat_opens(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(srnn_drake.station.harness, "StartMeshcat", pytest.fail)
    assert main(["live", "--scenario", "e3_timeline", "--out", str(tmp_path / "run")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # no URL printed
    assert captured.err.startswith("srnn-drake: error: events: live mode")


def test_missing_values_print_why_not_none(tmp_path, capsys):
    assert main(["run", "--backend", "kinematic", "--scenario", "free_space",
                 "--duration", "1.6", "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "None" not in out
    assert "first_collision_time_s: none (no collision)" in out
