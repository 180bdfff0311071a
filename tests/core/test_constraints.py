"""Parameter constraints live with their component (nodgaze.core.constraints) and are read from the target."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf

from nodgaze.core.config import check_target_node
from nodgaze.core.constraints import THIRD_PARTY, Interval, Options, check_value, constraints_of
from nodgaze.core.errors import ConfigError


def test_an_interval_refuses_what_is_not_a_number_in_it():
    lr = Interval(0, 10, lo_open=True)
    assert check_value(1e-3, lr) is None and check_value([1e-3, 0.1], lr) is None
    assert "got 'abc'" in check_value("abc", lr)
    assert "(0, 10]" in check_value(0, lr) and "(0, 10]" in check_value(10.5, lr)
    assert check_value(True, lr) is not None  # a bool is no number
    assert "whole number" in check_value(2.5, Interval(1, 5, integer=True))
    assert check_value(None, lr) is None  # null is the annotation's business


def test_options_may_be_computed_when_checked():
    assert check_value("b", Options(("a", "b"))) is None
    assert "one of a, b; got 'c'" in check_value("c", Options(lambda: ("a", "b")))
    assert "among a, b; got 'c'" in check_value(["a", "c"], Options(("a", "b")))


def test_rules_are_the_owners_not_a_names():
    """Two components with a parameter of the same name keep their own rules (no table by bare name)."""
    from nodgaze.gaze.gazenet import GazeNet
    from nodgaze.gaze.nets import CLGMNet, MPIIGazeNet
    from nodgaze.redirection.net import RedirectionNet

    assert constraints_of(CLGMNet, "nodgaze.gaze.nets.CLGMNet")["channels"] == Interval(1, 4096)
    assert "channels" not in constraints_of(MPIIGazeNet, "nodgaze.gaze.nets.MPIIGazeNet")
    assert constraints_of(GazeNet, "nodgaze.gaze.gazenet.GazeNet")["width"] == Interval(0, 16, lo_open=True)
    assert "width" not in constraints_of(RedirectionNet, "nodgaze.redirection.net.RedirectionNet")
    assert "lr" in THIRD_PARTY["torch.optim.Adam"]


def test_a_target_node_is_checked_with_its_own_and_its_forwarded_rules():
    ok = {"_target_": "nodgaze.redirection.data.render_groups", "_partial_": True, "num_groups": 4, "group_size": 3}
    check_target_node(OmegaConf.create(ok), "redirection.data.source")
    # group_size is render_groups' own rule; supersample reaches render_samples through **render_kwargs
    for k, v, allowed in (("group_size", 1, "[2, 100000]"), ("supersample", 0, "[1, 16]"),
                          ("blur_sigma", 0.0, "(0, 100]"), ("domain", "cartoon", "synthetic, real_like")):
        with pytest.raises(ConfigError, match=r"redirection\.data\.source\." + k) as e:
            check_target_node(OmegaConf.create({**ok, k: v}), "redirection.data.source")
        assert allowed in str(e.value)
