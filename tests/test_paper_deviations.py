"""PAPER_DEVIATIONS: the settings that differ from the paper, as the report tables them."""

import dataclasses
import re

import pytest

from flexarm.experiments import config
from flexarm.experiments.inverse import InverseConfig


def test_a_plain_tuple_of_frozen_records_with_the_four_fields():
    assert isinstance(config.PAPER_DEVIATIONS, tuple) and config.PAPER_DEVIATIONS
    for d in config.PAPER_DEVIATIONS:
        assert [f.name for f in dataclasses.fields(d)] == ["setting", "paper", "ours", "reason"]
        assert all(isinstance(v, str) and v.strip() for v in dataclasses.astuple(d))
        with pytest.raises(dataclasses.FrozenInstanceError):
            d.ours = "x"
    assert len({d.setting for d in config.PAPER_DEVIATIONS}) == len(config.PAPER_DEVIATIONS)


def test_each_named_field_exists_and_ours_is_its_default():
    defaults = InverseConfig()
    for d in config.PAPER_DEVIATIONS:
        m = re.search(r"\(InverseConfig\.(\w+)\)", d.setting)
        if m is None:
            continue
        value = getattr(defaults, m.group(1))
        text = f"'{value}'" if isinstance(value, str) else None
        if text is not None:
            assert text in d.ours, (d.setting, value)


def test_what_the_paper_states_is_not_a_deviation():
    """Settings the paper states are the defaults: motor-shaft encoders, Kp = 3, K_S = 0.4,
    T = 0.01 s, the 50 Hz low-pass, 10 states, the rate step."""
    from flexarm.experiments.dsfb import DSFBConfig

    c = InverseConfig()
    assert c.encoder_gear_ratio == config.MOTOR_SHAFT and c.kp == 3.0 and c.period == 0.01
    assert c.cutoff_hz == 50.0 and c.order == 10 and c.ramp_time == 0.0
    assert DSFBConfig().ks == 0.4
    assert all(isinstance(c.strain_range, float) for c in (InverseConfig(), DSFBConfig()))
    assert DSFBConfig().strain_range == InverseConfig().strain_range == config.STRAIN_RANGE_UE


def test_the_strain_range_chosen_after_a_failed_run_is_listed_with_its_value():
    (d,) = [d for d in config.PAPER_DEVIATIONS if "strain_range" in d.setting]
    assert f"{config.STRAIN_RANGE_UE:g}" in d.ours and "after a run failed" in d.reason
