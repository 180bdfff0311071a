"""Task ``adaptation``: the whole few-shot protocol of thesis chapter 6 in one run (docs/adaptation.md).

1. the generic estimator (GazeNet) on the training subjects of ``cfg.data`` (cross-subject error on
   the test subjects: ``cross_subject_deg``, §6.6.2);
2. the redirection net pre-trained on synthetic groups (§6.4.2), then adapted to the training subjects
   with the frozen estimator (§6.4.3) unless ``redirection.domain_adaptation.enabled=false``;
3. DiffNet on same-subject pairs of the training subjects (§6.6.3);
4. the protocol (§6.6.4-6.6.5) on the test subjects: ``<method>_n<n>_deg`` for every method and n,
   ``redftadap_improved_share_n<n>``, per-subject errors in ``per_subject.csv``; with
   ``adaptation.t_curve`` also ``redftadap_t<t>_n<n>_deg`` (Fig. 6.6) and ``t_curve.png``.
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from nodgaze.core.errors import ConfigError
from nodgaze.core.provenance import git_commit
from nodgaze.core.results import ResultsWriter
from nodgaze.core.training import make_trainer
from nodgaze.redirection.tasks import REDIRECTION_CONSTRAINTS
from nodgaze.core.constraints import COUNT0, LR, NONNEG, POSITIVE, SEED, SIZE, UNIT, Interval, Options, reads

log = logging.getLogger(__name__)

METHODS = ("linadap", "svradap", "ftadap", "diffnet", "redftadap", "redftadap_noda")

_COUNT = Interval(1, 100_000)
#: the ``adaptation`` group's keys (conf/adaptation/default.yaml, thesis §6.5-6.6)
ADAPTATION_CONSTRAINTS = {
    "ns": _COUNT, "rounds": _COUNT, "t": Interval(0, 100_000), "t_curve": Interval(0, 100_000), "seed": SEED,
    "methods": Options(METHODS), "protocol_split": Options(("test", "val")),
    "dg": {"mode": Options(("continuous", "discrete"))},
    "ftadap": {"epochs": COUNT0, "lr": LR, "momentum": UNIT, "lr_select": LR, "select_rounds": _COUNT},
    "redftadap": {"epochs_mixed": COUNT0, "epochs_original": COUNT0},
    "linadap": {"ridge": NONNEG},
    "svradap": {"C": POSITIVE, "epsilon": NONNEG},
    "diffnet": {"num_pairs": SIZE, "val_pairs": SIZE, "epochs": COUNT0, "lr": LR, "batch_size": Interval(1, 1_000_000),
                "hidden": Interval(1, 65_536)},
}


def train_diffnet(cfg: DictConfig, writer: ResultsWriter, estimator, datamodule):
    """DiffNet (VGG trunk from the estimator) on ``num_pairs`` same-subject pairs of the training split."""
    from torch.utils.data import DataLoader

    from nodgaze.adaptation.diffnet import DiffNetModule
    from nodgaze.adaptation.methods import DiffNet
    from nodgaze.data.datamodule import GazePairDataset

    dc = cfg.adaptation.diffnet
    loaders = []
    for split, n, seed in (("train", dc.num_pairs, 0), ("val", dc.val_pairs, 1)):
        s = datamodule.splits[split] if len(datamodule.splits[split]) else datamodule.splits["train"]
        s = s.select(np.arange(len(s)))
        s.group = s.subject.copy()  # pairs of one subject
        loaders.append(DataLoader(GazePairDataset(s, s.pairs(int(n), seed)), batch_size=int(dc.batch_size),
                                  shuffle=split == "train"))
    net = DiffNet.from_estimator(estimator, hidden=int(dc.hidden))
    module = DiffNetModule(net, lr=dc.lr)
    trainer = make_trainer(cfg, writer, "diffnet", dc.epochs)
    trainer.fit(module, train_dataloaders=loaders[0], val_dataloaders=loaders[1])
    m = {"diffnet_val_diff_error_deg": float(trainer.callback_metrics.get("diffnet/val_diff_error_deg", np.nan))}
    writer.write_metrics(m, tensorboard=False)
    return net.eval(), m


def select_ft_lr(cfg: DictConfig, estimator, val) -> tuple[float, dict]:
    """The fine-tuning learning rate of FTAdap (and RedFTAdap) chosen on the validation subjects.

    FTAdap at n = max(ns) for every rate of ``adaptation.ftadap.lr_select`` on ``val`` (never a test
    subject), ``adaptation.ftadap.select_rounds`` rounds; the rate of the lowest mean error wins.
    """
    from nodgaze.adaptation.methods import FTAdap
    from nodgaze.adaptation.protocol import run_protocol

    ac = cfg.adaptation
    n = max(int(v) for v in ac.ns)
    grid = [float(v) for v in ac.ftadap.lr_select]
    fac = {f"lr{lr:g}": (lambda lr: lambda s: FTAdap(estimator, epochs=ac.ftadap.epochs, lr=lr,
                                                     momentum=ac.ftadap.momentum))(lr) for lr in grid}
    res = run_protocol(val, fac, ns=[n], rounds=int(ac.ftadap.select_rounds), seed=int(ac.seed) + 1000)
    errs = {lr: res.mean(f"lr{lr:g}", n) for lr in grid}
    best = min(errs, key=errs.get)
    log.info("FTAdap learning rate on the validation subjects: %s -> %g", errs, best)
    return best, {f"ftadap_select_lr{lr:g}_val_deg": e for lr, e in errs.items()}


def method_factories(cfg: DictConfig, estimator, redirector, redirector_noda, diffnet, t: int | None = None,
                     ft_lr: float | None = None) -> dict:
    """``{name: factory(seed) -> Adapter}`` for the methods named in ``adaptation.methods``."""
    from nodgaze.adaptation import methods as M
    from nodgaze.redirection.angles import dg_range

    ac = cfg.adaptation
    dg = dg_range(**ac.dg)
    t = int(ac.t if t is None else t)
    ft = dict(lr=float(ac.ftadap.lr if ft_lr is None else ft_lr), momentum=float(ac.ftadap.momentum))
    red = dict(t=t, epochs_mixed=int(ac.redftadap.epochs_mixed), epochs_original=int(ac.redftadap.epochs_original), **ft)
    all_f = {
        "linadap": lambda s: M.LinAdap(estimator, ridge=ac.linadap.ridge),
        "svradap": lambda s: M.SVRAdap(estimator, C=ac.svradap.C, epsilon=ac.svradap.epsilon),
        "ftadap": lambda s: M.FTAdap(estimator, epochs=ac.ftadap.epochs, **ft),
        "diffnet": lambda s: M.DiffNetAdap(diffnet),
        "redftadap": lambda s: M.RedFTAdap(estimator, redirector, dg, seed=s, **red),
        "redftadap_noda": lambda s: M.RedFTAdap(estimator, redirector_noda, dg, seed=s, **red),
    }
    names = list(ac.methods)
    bad = [m for m in names if m not in all_f]
    if bad:
        raise ConfigError("adaptation.methods", f"unknown {bad}; allowed: {list(METHODS)}")
    return {m: all_f[m] for m in names}


def _write_per_subject(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["method", "n", "subject", "error_deg"])
        w.writeheader()
        w.writerows(rows)


@reads(adaptation=ADAPTATION_CONSTRAINTS, redirection=REDIRECTION_CONSTRAINTS)
def evaluate_adaptation(cfg: DictConfig, writer: ResultsWriter) -> dict:
    from nodgaze.adaptation.protocol import run_protocol
    from nodgaze.redirection.tasks import adapt_redirection, pretrain_redirection, save_redirection_grid, train_estimator

    ac = cfg.adaptation
    if int(ac.rounds) < 1:
        raise ConfigError("adaptation.rounds", f"must be >= 1, got {ac.rounds}")
    ns = [int(n) for n in ac.ns]
    if not ns or min(ns) < 1:
        raise ConfigError("adaptation.ns", f"must be a list of reference counts >= 1, got {list(ac.ns)}")
    metrics: dict = {"adaptation_config": OmegaConf.to_yaml(ac).strip().replace("\n", "; "), "commit": git_commit()}
    module, datamodule, m = train_estimator(cfg, writer)
    estimator = module.net.eval()
    metrics.update(m)
    metrics["data_fingerprint"] = str(datamodule.samples.meta.get("fingerprint") or datamodule.samples.meta.get("cache", ""))
    names = set(ac.methods)
    red_noda = red_da = diffnet = None
    if names & {"redftadap", "redftadap_noda"}:
        red_noda, m, _ = pretrain_redirection(cfg, writer)
        metrics.update(m)
        red_da = red_noda
        if cfg.redirection.domain_adaptation.enabled:
            red_da, m = adapt_redirection(cfg, writer, red_noda, estimator, datamodule)
            metrics.update(m)
        save_redirection_grid(writer, red_da, datamodule.splits["test"], "redirection_grid")
        save_redirection_grid(writer, red_noda, datamodule.splits["test"], "redirection_grid_noda")
    if "diffnet" in names:
        diffnet, m = train_diffnet(cfg, writer, estimator, datamodule)
        metrics.update(m)
    split = str(ac.protocol_split)  # val: the protocol on the validation subjects (hparams_search=adaptation_lr)
    test = datamodule.splits[split]
    if not len(test):
        raise ConfigError("adaptation.protocol_split", f"the {split} split has no subjects (data.val_subjects)")
    ft_lr = float(ac.ftadap.lr)
    if ac.ftadap.get("lr_select"):
        if not len(datamodule.splits["val"]):
            raise ConfigError("adaptation.ftadap.lr_select", "needs validation subjects (data.val_subjects > 0)")
        ft_lr, m = select_ft_lr(cfg, estimator, datamodule.splits["val"])
        metrics.update(m)
    metrics["ftadap_lr"] = ft_lr
    factories = method_factories(cfg, estimator, red_da, red_noda, diffnet, ft_lr=ft_lr)
    res = run_protocol(test, factories, ns=ns, rounds=int(ac.rounds), seed=int(ac.seed))
    if split == "val":  # what a search minimises; never the test subjects
        metrics.update(res.metrics("val/"))
        metrics["val/adapted_error_deg"] = float(np.nanmean([res.mean(m, max(ns)) for m in factories]))
    else:
        metrics.update(res.metrics())
    metrics["num_protocol_subjects"] = len(res.subjects)
    if {"redftadap", "ftadap", "diffnet"} <= names:
        for n in ns:
            metrics[f"redftadap_improved_share_n{n}"] = res.improved_share(n)
    rows = res.rows()
    writer.write_metrics(metrics, tensorboard=False)
    if ac.t_curve:
        metrics.update(_t_curve(cfg, writer, estimator, red_da, test, rows, ft_lr))
    _write_per_subject(Path(writer.run_dir) / "per_subject.csv", rows)
    return metrics


def _t_curve(cfg, writer, estimator, redirector, test, rows, ft_lr) -> dict:
    """RedFTAdap at n = max(ns) for every t of ``adaptation.t_curve`` on paired draws (thesis Fig. 6.6)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nodgaze.adaptation.protocol import run_protocol

    ac = cfg.adaptation
    n = max(int(v) for v in ac.ns)
    ts = [int(t) for t in ac.t_curve]
    factories = {f"t{t}": method_factories(cfg, estimator, redirector, redirector, None, t=t, ft_lr=ft_lr)["redftadap"]
                 for t in ts}
    res = run_protocol(test, factories, ns=[n], rounds=int(ac.rounds), seed=int(ac.seed))
    out = {}
    for t in ts:
        out[f"redftadap_t{t}_n{n}_deg"] = res.mean(f"t{t}", n)
        out[f"redftadap_t{t}_n{n}_round_std_deg"] = res.round_std(f"t{t}", n)
        writer.add_scalar(f"t_curve/redftadap_n{n}_deg", out[f"redftadap_t{t}_n{n}_deg"], t)
    rows += [dict(r, method=f"redftadap_{r['method']}") for r in res.rows()]
    fig, ax = plt.subplots(figsize=(4.5, 3))
    ax.errorbar(ts, [out[f"redftadap_t{t}_n{n}_deg"] for t in ts], yerr=[out[f"redftadap_t{t}_n{n}_round_std_deg"] for t in ts],
                marker="o", capsize=3)
    ax.set_xlabel("t (redirected samples per reference)")
    ax.set_ylabel(f"RedFTAdap error, n = {n} (deg)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    writer.save_figure(fig, "t_curve.png", tag="t_curve/figure")
    plt.close(fig)
    return out
