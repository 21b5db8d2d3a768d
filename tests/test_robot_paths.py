"""Description paths: read, change and list the numbers of a description by name."""

from __future__ import annotations

import pytest

from flexarm.errors import FlexarmError
from flexarm.robot import load_robot, parse_robot
from flexarm.robot.paths import (
    format_path,
    get_value,
    numeric_paths,
    parse_path,
    to_yaml,
    with_values,
)


@pytest.fixture(scope="module")
def gifu():
    return load_robot("gifu-3dof")


def test_parse_and_format_round_trip():
    for p in ("joints[1].link.section.height", "joints[0].hub.inertia[2]", "home[0]", "name"):
        assert format_path(parse_path(p)) == p
    assert parse_path("joints[12].motor.gear_ratio") == ("joints", 12, "motor", "gear_ratio")


@pytest.mark.parametrize("bad", ["", "  ", "[0].a", ".joints", "joints[x]", "joints[1]..link",
                                 "joints[-1]", "joints[1]link"])
def test_malformed_paths_are_user_errors(bad):
    with pytest.raises(FlexarmError):
        parse_path(bad)


def test_get_value_reads_the_file_values(gifu):
    assert get_value(gifu, "joints[1].link.section.height") == 0.020
    assert get_value(gifu, "joints[2].link.payload.mass") == 0.402
    assert get_value(gifu, "joints[0].hub.inertia[2]") == 0.02
    assert get_value(gifu, "joints[1].motor.velocity_gain") == 60.0
    # a named material is addressed by its values
    assert get_value(gifu, "joints[1].link.material.E") == 193e9


@pytest.mark.parametrize("path, words", [
    ("joints[5].motor.gear_ratio", "out of range"),
    ("joints[1].link.section.heigth", "no field 'heigth'"),
    ("joints[0].link.length", "not given"),
    ("joints[1].link.material", "not a number"),
    ("joints[0].hub.inertia", "list or vector"),
    ("joints[1].motor", "group of fields"),
    ("joints.motor", "select an entry"),
])
def test_bad_paths_name_the_path_and_reason(gifu, path, words):
    with pytest.raises(FlexarmError) as e:
        get_value(gifu, path)
    assert str(e.value).startswith(path) and words in str(e.value)


def test_with_values_changes_only_the_named_numbers(gifu):
    new = with_values(gifu, {"joints[2].link.payload.mass": 0.9,
                             "joints[0].hub.inertia[2]": 0.05,
                             "joints[1].link.material.E": 180e9})
    assert get_value(new, "joints[2].link.payload.mass") == 0.9
    assert get_value(new, "joints[0].hub.inertia[2]") == 0.05
    assert get_value(new, "joints[1].link.material.E") == 180e9
    assert get_value(new, "joints[1].link.material.rho") == 7930.0
    changed = [p for p in numeric_paths(gifu) if get_value(gifu, p) != get_value(new, p)]
    assert sorted(changed) == sorted(["joints[2].link.payload.mass", "joints[0].hub.inertia[2]",
                                      "joints[1].link.material.E"])
    assert get_value(gifu, "joints[2].link.payload.mass") == 0.402   # the original is untouched


def test_link_length_keeps_dh_a_in_step():
    d = parse_robot({"joints": [{"dh": {"a": 0.5}, "link": {
        "length": 0.5, "material": "steel",
        "section": {"shape": "rectangle", "height": 0.02, "width": 0.005}}}]})
    new = with_values(d, {"joints[0].link.length": 0.6})
    assert new.joints[0].dh.a == 0.6 and new.joints[0].link.length == 0.6


def test_schema_rejects_bad_new_values(gifu):
    with pytest.raises(FlexarmError, match=r"joints\[1\]\.link\.section\.height"):
        with_values(gifu, {"joints[1].link.section.height": -0.01})
    with pytest.raises(FlexarmError, match="finite"):
        with_values(gifu, {"joints[1].link.section.height": float("nan")})
    with pytest.raises(FlexarmError, match="must be a number"):
        with_values(gifu, {"joints[1].link.section.height": "thick"})
    with pytest.raises(FlexarmError, match="not a number"):
        with_values(gifu, {"joints[1].link.material": 3.0})


def test_numeric_paths_cover_every_number(gifu):
    paths = numeric_paths(gifu)
    assert "joints[1].link.section.height" in paths and "home[2]" in paths
    assert "joints[1].link.material.G" in paths
    assert len(paths) == len(set(paths))
    for p in paths:
        get_value(gifu, p)   # every listed path can be read


def test_yaml_round_trip_is_the_same_description(gifu):
    import yaml
    back = parse_robot(yaml.safe_load(to_yaml(gifu)))
    assert back == gifu


def test_every_entry_path_sets_all_and_reads_one_agreed_value(gifu):
    """``joints[*].motor.coulomb`` sets the field on each joint; it reads a value only where
    every entry has the same one, else names the entries that differ."""
    assert format_path(parse_path("joints[*].motor.coulomb")) == "joints[*].motor.coulomb"
    d = with_values(gifu, {"joints[*].motor.coulomb": 0.3})
    assert [j.motor.coulomb for j in d.joints] == [0.3, 0.3, 0.3]
    assert get_value(d, "joints[*].motor.coulomb") == 0.3
    assert [j.motor.velocity_gain for j in d.joints] == [j.motor.velocity_gain
                                                          for j in gifu.joints]
    with pytest.raises(FlexarmError, match=r"joints\[\*\]\.motor\.velocity_gain: the entries "
                                           r"differ \(60, 60, 30\)"):
        get_value(gifu, "joints[*].motor.velocity_gain")
    with pytest.raises(FlexarmError, match=r"joints\[0\]\.link is not given"):
        with_values(gifu, {"joints[*].link.length": 0.5})
    with pytest.raises(FlexarmError, match=r"joints\[1\]\.motor\.coulomb"):
        with_values(gifu, {"joints[*].motor.coulomb": -1.0})
    with pytest.raises(FlexarmError, match="cannot take"):
        get_value(gifu, "name[*]")
