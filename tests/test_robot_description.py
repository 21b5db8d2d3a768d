"""Robot description files: presets, schema, one clear message per bad field."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from flexarm.errors import FlexarmError
from flexarm.robot import PRESETS, load_robot, parse_robot, section_properties


@pytest.fixture(scope="module")
def gifu_dict():
    return load_robot("gifu-3dof").model_dump()


def test_presets_load():
    for name in PRESETS:
        d = load_robot(name)
        assert d.name == name
        assert len(d.home) == d.n_joints


def test_gifu_geometry_is_the_papers():
    d = load_robot("gifu-3dof")
    assert d.n_joints == 3
    assert d.joints[0].link is None and d.joints[0].dh.alpha == pytest.approx(np.pi / 2)
    assert d.joints[1].link.length == 0.569 and d.joints[2].link.length == 0.57
    assert d.joints[1].link.material == "SUS304" and d.joints[2].link.material == "A2017"
    assert d.joints[1].counterweight is not None and d.joints[2].counterweight is not None
    assert d.joints[2].link.payload.mass > 0
    assert np.allclose(d.gravity_vector, [0, 0, -9.81])


def test_rectangle_section_properties():
    d = load_robot("gifu-3dof")
    p = section_properties(d.joints[1].link)
    h, b = d.joints[1].link.section.height, d.joints[1].link.section.width
    assert (h, b) == (0.020, 0.0068)  # the calibrated flat bar (docs/robot-description.md)
    assert p["rhoA"] == pytest.approx(7930 * h * b)
    assert p["EI_in"] == pytest.approx(193e9 * b * h**3 / 12)
    assert p["EI_out"] == pytest.approx(193e9 * h * b**3 / 12)
    assert p["EI_in"] > p["EI_out"]


def test_planar_gravity_switch():
    d = load_robot("planar-2link").model_dump()
    d["planar"] = {"gravity": False}
    assert not np.any(parse_robot(d).gravity_vector)


def _mod(base, path, value):
    d = copy.deepcopy(base)
    cur = d
    for p in path[:-1]:
        cur = cur[p]
    if value is KeyError:
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    return d


BAD = [
    (("joints",), KeyError, "joints: Field required"),
    (("joints", 1, "link", "length"), -0.5,
     "joints[1].link.length: Input should be greater than 0"),
    (("joints", 1, "link", "material"), "unobtainium", "joints[1].link.material: unknown material"),
    (("joints", 1, "link", "section"), {"shape": "hexagon"}, "joints[1].link.section: Input tag"),
    (("joints", 1, "link", "section", "height"), 0.0, "joints[1].link.section.height"),
    (("joints", 1, "link", "modes", "in_plane"), -1, "joints[1].link.modes.in_plane"),
    (("joints", 1, "link", "modes", "torsion"), 13, "joints[1].link.modes.torsion"),
    (("joints", 1, "link", "damping"), 1.5, "joints[1].link.damping: modal damping ratios"),
    (("joints", 0, "frame"), {"xyz": [0, 0, 0]}, "joints[0]: give exactly one of dh or frame"),
    (("joints", 1, "dh", "a"), 0.3, "joints[1]: dh.a (0.3) must equal link.length"),
    (("joints", 2, "link", "payload", "mass"), -1.0, "joints[2].link.payload.mass"),
    (("joints", 1, "counterweight", "distance"), 0.0, "joints[1].counterweight.distance"),
    (("gravity",), [0, 0], "gravity: must be a vector"),
    (("home",), [0.0], "home must list one angle per joint"),
    (("joints", 1, "link", "lenght"), 0.5, "joints[1].link.lenght: unknown field"),
    (("joints", 1, "motor", "gear_ratio"), 0.0, "joints[1].motor.gear_ratio"),
    (("joints", 1, "link", "section"), {"shape": "raw", "rhoA": 1.0, "EI_out": 2.0},
     "joints[1].link.section.EI_in: Field required"),
    (("joints", 1, "link", "section"),
     {"shape": "tube", "outer_diameter": 0.01, "inner_diameter": 0.02},
     "joints[1].link.section: inner_diameter must be smaller"),
    (("actuator",), "hydraulic", "actuator: Input should be 'torque' or 'servo'"),
    (("joints", 0, "hub", "inertia"), [1, 2], "joints[0].hub.inertia"),
    (("joints", 1, "link", "length"), float("nan"),
     "joints[1].link.length: Input should be a finite"),
    (("joints", 0, "dh", "alpha"), "ninety", "joints[0].dh.alpha: Input should be a valid number"),
    (("joints", 1, "link", "material"), {"E": -1, "G": 1, "rho": 1}, "joints[1].link.material"),
]


@pytest.mark.parametrize("path,value,message", BAD, ids=[".".join(map(str, b[0])) for b in BAD])
def test_bad_field_gets_one_clear_message(gifu_dict, path, value, message):
    with pytest.raises(FlexarmError) as exc:
        parse_robot(_mod(gifu_dict, path, value), "bad.yaml")
    text = str(exc.value)
    assert text.startswith("bad.yaml: ")
    assert message in text
    assert "\n" not in text


def test_bad_yaml_and_missing_file(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("joints: [\n  - {dh: \n", encoding="utf-8")
    with pytest.raises(FlexarmError, match="not valid YAML"):
        load_robot(str(p))
    p.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(FlexarmError, match="must be a YAML mapping"):
        load_robot(str(p))
    with pytest.raises(FlexarmError, match="neither a preset"):
        load_robot(str(tmp_path / "missing.yaml"))


def test_yaml_is_safe_loaded(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("joints: !!python/object/apply:os.system ['echo hi']\n", encoding="utf-8")
    with pytest.raises(FlexarmError, match="not valid YAML"):
        load_robot(str(p))


@pytest.mark.parametrize("name,target", [
    ("planar-2link", [1.4, 5.1, 5.3, 32.4]),
    ("planar-2link-horizontal", [0.48, 1.8, 2.18, 15.9]),
])
def test_planar_presets_match_the_lectures_link_frequencies(name, target):
    from flexarm.dynamics import load_model

    m = load_model(name)
    # the lecture's two modes per link (the horizontal preset carries a third: with two its
    # fourth coupled frequency is 14 % high)
    f = np.concatenate([ln.modes_in.freq_hz[:2] for ln in m.built.links])
    assert np.allclose(f, target, rtol=2e-3)
    assert m.n_modes == (4 if name == "planar-2link" else 6) and m.n_joints == 2


@pytest.mark.parametrize("section,torsion", [
    ({"shape": "rectangle", "width": 0.02, "height": 0.0065}, 1),
    ({"shape": "tube", "outer_diameter": 0.025, "inner_diameter": 0.021}, 1),
    ({"shape": "raw", "rhoA": 1.0, "EI_in": 2.0, "EI_out": 2.0, "GJ": 1.5, "rhoIp": 1e-4}, 1),
    ({"shape": "raw", "rhoA": 1.0, "EI_in": 2.0, "EI_out": 2.0}, 0),
    ({"shape": "raw", "rhoA": 1.0, "EI_in": 2.0, "EI_out": 2.0, "GJ": 1.5}, 0),
])
def test_mode_count_defaults_torsion_where_the_section_twists(section, torsion):
    """Modes left out: 3 per bending plane and one torsion mode where the section has a
    finite GJ and ρI_p (every rectangle and tube, a raw section giving both), else none;
    an explicit count is kept."""
    link = {"length": 0.5, "section": section}
    if section["shape"] != "raw":
        link["material"] = "A2017"
    d = parse_robot({"name": "one", "joints": [{"dh": {"alpha": 0.0}, "link": link}]})
    m = d.joints[0].link.modes
    assert (m.in_plane, m.out_of_plane, m.torsion) == (3, 3, torsion)
    link["modes"] = {"torsion": 2}
    d = parse_robot({"name": "one", "joints": [{"dh": {"alpha": 0.0}, "link": link}]})
    assert d.joints[0].link.modes.torsion == 2
