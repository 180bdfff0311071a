"""Redirection net: an untrained net is the identity; eq. 6.4 training on renderer groups lowers the loss;
the domain-adaptation steps change exactly the parameters of thesis §6.4.3."""

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from nodgaze.data.datamodule import GazePairDataset
from nodgaze.gaze.gazenet import GazeNet
from nodgaze.redirection.angles import dg_range
from nodgaze.redirection.data import render_groups
from nodgaze.redirection.module import RedirectionDAModule, redirection_loss
from nodgaze.redirection.net import RedirectionNet


def test_untrained_net_redirects_nothing():
    torch.manual_seed(0)
    net = RedirectionNet(channels=4, cond_features=4)
    img = torch.rand(2, 1, 36, 60)
    out, _ = net.redirect(img, torch.full((2, 2), 0.2), torch.zeros(2, 2))
    assert torch.allclose(out, img, atol=1e-5)


@pytest.fixture(scope="module")
def groups(shared_dir, tmp_path_factory):
    return render_groups(num_groups=12, group_size=4, domain="synthetic", seed=3, shared_dir=shared_dir,
                         cache=False, num_workers=1)


def test_groups_share_head_pose_and_differ_in_gaze(groups):
    samples, seg = groups
    assert seg.shape == samples.images.shape and set(np.unique(seg)) <= {0, 1, 2}
    for g in np.unique(samples.group):
        m = samples.group == g
        assert m.sum() == 4
        assert np.ptp(samples.head[m], axis=0).max() < 1e-6
        assert np.ptp(samples.gaze[m], axis=0).max() > np.radians(1)


def test_training_on_a_tiny_group_set_lowers_the_loss(groups):
    samples, seg = groups
    torch.manual_seed(0)
    ds = GazePairDataset(samples, samples.pairs(48, seed=0), seg)
    batch = next(iter(DataLoader(ds, batch_size=48)))
    net = RedirectionNet(channels=6, cond_features=8)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    first = redirection_loss(net, batch)
    for _ in range(30):
        opt.zero_grad()
        loss = redirection_loss(net, batch)["loss"]
        loss.backward()
        opt.step()
    last = redirection_loss(net, batch)
    assert float(first["loss"].detach()) == pytest.approx(float(first["identity_l1"] + first["seg_l1"].detach()), rel=1e-4)
    # measured: 0.129 -> 0.114 (-11 %) in 30 steps; both terms of eq. 6.4 fall
    assert float(last["loss"].detach()) < 0.94 * float(first["loss"].detach())
    assert float(last["seg_l1"]) < float(first["seg_l1"])
    assert float(last["image_l1"]) < float(first["image_l1"])


def _snapshot(module):
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _changed(before, module):
    return {k for k, v in module.state_dict().items() if not torch.equal(before[k], v)}


def test_domain_adaptation_steps_change_exactly_their_parameters():
    torch.manual_seed(0)
    net = RedirectionNet(channels=4, cond_features=4)
    torch.nn.init.normal_(net.to_field.weight, std=0.5)  # a "pre-trained" net with a non-zero field
    est = GazeNet(width=0.0625, hidden=16)
    est.eval()
    module = RedirectionDAModule(net, est, dg_range(), lr=100.0, momentum=0.0)  # large: every touched weight moves
    module.train()
    assert not est.training and all(not p.requires_grad for p in est.parameters())
    opts = module.configure_optimizers()
    module.optimizers = lambda: opts  # the two optimisers Lightning would hand back
    module.manual_backward = lambda loss: loss.backward()
    module.log = lambda *a, **k: None
    yy, xx = torch.meshgrid(torch.arange(36.0), torch.arange(60.0), indexing="ij")
    blob = torch.exp(-((xx - 30) ** 2 + (yy - 18) ** 2) / 40.0)
    batch = {"image": (blob + 0.1 * torch.rand(4, 1, 36, 60)).clamp(0, 1), "head": 0.3 * torch.randn(4, 2),
             "gaze": 0.3 * torch.randn(4, 2)}
    names = {id(p): n for n, p in net.named_parameters()}
    enc = {names[id(p)] for p in net.image_encoder_parameters()}
    cond = {names[id(p)] for p in net.condition_parameters()}
    est_before = _snapshot(est)

    before = _snapshot(net)
    module.training_step(batch, 0)  # even batch: cycle loss (eq. 6.5)
    changed = _changed(before, net)
    assert changed and changed <= enc
    assert {n.split(".")[0] for n in changed} == {"image_encoder"}

    before = _snapshot(net)
    module.training_step(batch, 1)  # odd batch: gaze loss (eq. 6.6)
    changed = _changed(before, net)
    assert changed and changed <= cond
    assert {n.split(".")[0] for n in changed} == {"head_branch", "dg_branch"}
    assert len(changed) >= len(cond) - 2
    assert not _changed(est_before, est)  # weights and BN statistics of the frozen estimator


def test_deep_cycle_step_leaves_the_skip_stages_frozen():
    torch.manual_seed(0)
    net = RedirectionNet(channels=4, cond_features=4)
    torch.nn.init.normal_(net.to_field.weight, std=0.5)
    est = GazeNet(width=0.0625, hidden=16).eval()
    module = RedirectionDAModule(net, est, dg_range(), lr=100.0, momentum=0.0, cycle_params="deep", cycle_every=2,
                                 gaze_lr=50.0)
    opts = module.configure_optimizers()
    assert opts[1].param_groups[0]["lr"] == 50.0 and opts[0].param_groups[0]["lr"] == 100.0
    module.optimizers = lambda: opts
    module.manual_backward = lambda loss: loss.backward()
    module.log = lambda *a, **k: None
    batch = {"image": torch.rand(4, 1, 36, 60), "head": 0.3 * torch.randn(4, 2), "gaze": 0.3 * torch.randn(4, 2)}
    steps = []
    for b in range(3):  # cycle_every=2: batch 0 cycle, 1 and 2 gaze
        before = _snapshot(net)
        module.training_step(batch, b)
        steps.append({n.split(".")[0] + "." + n.split(".")[1] for n in _changed(before, net)})
    assert steps[0] == {"image_encoder.stage3"}  # the full/half-resolution skip stages stay frozen
    assert steps[1] == steps[2] == {"head_branch.0", "head_branch.2", "dg_branch.0", "dg_branch.2"}


def test_achieved_redirection_of_the_identity_and_of_an_exact_redirector():
    from nodgaze.core.samples import GazeSamples
    from nodgaze.redirection.achieved import achieved_redirection

    rng = np.random.default_rng(0)
    s = GazeSamples(images=rng.integers(0, 255, (50, 36, 60), dtype=np.uint8), gaze=np.zeros((50, 2)),
                    head=np.zeros((50, 2)), subject=np.zeros(50))

    class Reader(torch.nn.Module):  # an "estimator" that reads the gaze off two pixels
        def forward(self, img, head):
            return img[:, 0, 0, :2]

    class Exact(torch.nn.Module):  # writes dg into those pixels: redirects exactly as asked
        def redirect(self, img, dg, head):
            out = img.clone()
            out[:, 0, 0, :2] += dg
            return out, None

    ident = RedirectionNet(channels=4, cond_features=4)
    r0 = achieved_redirection(ident, Reader(), s, dg_range(), num=40, seed=1)
    assert r0["ratio"] == pytest.approx(0.0, abs=1e-6) and r0["error_deg"] == pytest.approx(r0["requested_deg"], rel=1e-5)
    assert 5 < r0["requested_deg"] < 15 and r0["num_pairs"] == 40
    r1 = achieved_redirection(Exact(), Reader(), s, dg_range(), num=40, seed=1)
    assert r1["ratio"] == pytest.approx(1.0, abs=1e-5) and r1["error_deg"] < 1e-3
    assert r1["requested_deg"] == pytest.approx(r0["requested_deg"])  # the same draws


def test_fixed_pairs_give_the_same_validation_loss_at_every_evaluation():
    """The DA's validation pairs carry their angle (drawn once), so a loss measured twice on an unchanged
    net is the same number, while fresh draws from the training generator (the old measure) differ."""
    from nodgaze.core.samples import GazeSamples
    from nodgaze.data.datamodule import GazeTorchDataset
    from nodgaze.redirection.module import FixedPairs

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    s = GazeSamples(images=rng.integers(0, 255, (40, 36, 60), dtype=np.uint8), gaze=0.2 * rng.standard_normal((40, 2)),
                    head=0.2 * rng.standard_normal((40, 2)), subject=np.zeros(40))
    net = RedirectionNet(channels=4, cond_features=4)
    torch.nn.init.normal_(net.to_field.weight, std=0.5)
    module = RedirectionDAModule(net, GazeNet(width=0.0625, hidden=16).eval(), dg_range(), seed=0).eval()
    pairs = FixedPairs(GazeTorchDataset(s), dg_range(), seed=3)
    assert torch.equal(pairs[5]["dg"], FixedPairs(GazeTorchDataset(s), dg_range(), seed=3)[5]["dg"])
    batch = next(iter(DataLoader(pairs, batch_size=40)))
    with torch.no_grad():
        fixed = [float(module.gaze_loss(batch)) for _ in range(2)] + [float(module.cycle_loss(batch)) for _ in range(2)]
        fresh = [float(module.gaze_loss({k: v for k, v in batch.items() if k != "dg"})) for _ in range(2)]
    assert fixed[0] == fixed[1] and fixed[2] == fixed[3]
    assert fresh[0] != fresh[1]
