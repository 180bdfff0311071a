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
import json
import logging
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from nodgaze.adaptation import methods as M
from nodgaze.adaptation.config import METHODS
from nodgaze.adaptation.diffnet import DiffNetModule
from nodgaze.adaptation.methods import DiffNet, FTAdap, RedFTAdap, SVRAdap
from nodgaze.adaptation.protocol import run_protocol
from nodgaze.core.components import ComponentStore
from nodgaze.core.errors import ConfigError
from nodgaze.core.provenance import git_commit
from nodgaze.core.results import ResultsWriter
from nodgaze.core.training import make_trainer
from nodgaze.data.datamodule import GazePairDataset
from nodgaze.redirection.angles import dg_range
from nodgaze.redirection.tasks import (adapt_redirection, pretrain_redirection, redirection_achieved,
                                       save_redirection_grid, train_estimator)

log = logging.getLogger(__name__)

#: the code behind the components this module trains or selects (:mod:`nodgaze.core.components`)
DIFFNET_CODE = ("adaptation/diffnet.py", "adaptation/methods.py", "adaptation/tasks.py", "data/datamodule.py",
                "core/training.py", "gaze/gazenet.py")
SELECT_CODE = ("adaptation/methods.py", "adaptation/protocol.py", "adaptation/tasks.py", "core/tensors.py")


def _json_saver(file: str):
    return lambda obj, folder: (Path(folder) / file).write_text(json.dumps(obj, sort_keys=True))


def _json_loader(file: str):
    return lambda folder: json.loads((Path(folder) / file).read_text())


def _stored(store: ComponentStore | None, name: str, config, train, save, load, code, data):
    """``store.get(...)[:2]``, or ``train()`` without a store or without an upstream key."""
    if store is None or None in data:
        return train()
    obj, m, _ = store.get(name, config, train, save, load, code=code, data=data)
    return obj, m


def train_diffnet(cfg: DictConfig, writer: ResultsWriter, estimator, datamodule, store: ComponentStore | None = None):
    """DiffNet (VGG trunk from the estimator) on ``num_pairs`` same-subject pairs of the training split.

    With a ``store``, reused when the same estimator (its key), ``adaptation.diffnet`` config and seed were
    trained before (:mod:`nodgaze.core.components`).
    """
    dc = cfg.adaptation.diffnet

    def train():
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
        return net, m

    def load(folder):
        net = DiffNet.from_estimator(estimator, hidden=int(dc.hidden))
        net.load_state_dict(torch.load(Path(folder) / "diffnet.pt", map_location="cpu", weights_only=True))
        return net

    net, m = _stored(store, "diffnet", {"diffnet": dc, "seed": cfg.get("seed")}, train,
                     lambda n, folder: torch.save(n.state_dict(), Path(folder) / "diffnet.pt"), load,
                     DIFFNET_CODE, [getattr(estimator, "estimator_key", None)])
    writer.write_metrics(m, tensorboard=False)
    return net.eval(), m


def _grid_errors(val, make, values, n: int, rounds: int, seed: int) -> list[float]:
    """Mean validation error at ``n`` references of ``make(value)`` for every value (paired draws)."""
    fac = {f"v{i}": (lambda v: lambda s: make(v))(v) for i, v in enumerate(values)}
    res = run_protocol(val, fac, ns=[n], rounds=rounds, seed=seed)
    errs = [res.mean(f"v{i}", n) for i in range(len(values))]
    return [e if np.isfinite(e) else float("inf") for e in errs]  # a diverged rate loses


def select_lr(cfg: DictConfig, val, make, grid, name: str) -> tuple[float, dict]:
    """A fine-tuning learning rate chosen on the validation subjects, the optimum bracketed.

    ``make(lr) -> Adapter`` is run at n = max(ns) for every rate of ``grid`` on ``val`` (never a test
    subject), ``adaptation.ftadap.select_rounds`` rounds; while the lowest mean error sits at an end of
    the grid, the grid is extended past that end by its own step (``adaptation.ftadap.lr_extend`` times
    at most), so the chosen rate is interior unless the extension limit is hit (``<name>_lr_interior``).
    Metrics: ``<name>_select_lr<lr>_val_deg`` for every rate tried, ``<name>_lr``, ``<name>_lr_grid``.
    """
    ac = cfg.adaptation
    n = max(int(v) for v in ac.ns)
    rounds, seed = int(ac.ftadap.select_rounds), int(ac.seed) + 1000
    grid = sorted({float(v) for v in grid})
    if not grid or min(grid) <= 0:
        raise ConfigError("adaptation.ftadap.lr_select", f"must be a list of positive rates, got {grid}")
    errs = dict(zip(grid, _grid_errors(val, make, grid, n, rounds, seed)))
    step = (grid[-1] / grid[0]) ** (1.0 / (len(grid) - 1)) if len(grid) > 1 else 10.0 ** 0.5
    for _ in range(int(ac.ftadap.lr_extend)):
        rates = sorted(errs)
        best = min(errs, key=errs.get)
        if len(rates) >= 3 and rates[0] < best < rates[-1]:
            break
        new = [best * step] if best == rates[-1] else [best / step]
        if len(rates) < 3:
            new = [rates[0] / step, rates[-1] * step]
        new = [float(f"{v:.2g}") for v in new]
        errs.update(zip(new, _grid_errors(val, make, new, n, rounds, seed)))
    rates = sorted(errs)
    best = min(errs, key=errs.get)
    log.info("%s learning rate on the validation subjects: %s -> %g", name, errs, best)
    m = {f"{name}_select_lr{lr:g}_val_deg": errs[lr] for lr in rates}
    m.update({f"{name}_lr": best, f"{name}_lr_grid": rates,
              f"{name}_lr_interior": bool(rates[0] < best < rates[-1])})
    return best, m


def select_ft_lr(cfg: DictConfig, estimator, val) -> tuple[float, dict]:
    """FTAdap's rate by :func:`select_lr` over ``adaptation.ftadap.lr_select``."""
    ac = cfg.adaptation
    return select_lr(cfg, val, lambda lr: FTAdap(estimator, epochs=ac.ftadap.epochs, lr=lr,
                                                  momentum=ac.ftadap.momentum), ac.ftadap.lr_select, "ftadap")


def select_redftadap_lr(cfg: DictConfig, estimator, redirector, val) -> tuple[float, dict]:
    """RedFTAdap's own rate (its training set is t + 1 times larger than FTAdap's) by :func:`select_lr`."""
    ac = cfg.adaptation
    dg = dg_range(**ac.dg)
    make = lambda lr: RedFTAdap(estimator, redirector, dg, t=int(ac.t), epochs_mixed=int(ac.redftadap.epochs_mixed),  # noqa: E731
                                epochs_original=int(ac.redftadap.epochs_original), lr=lr,
                                momentum=float(ac.ftadap.momentum), seed=int(ac.seed) + 2000)
    return select_lr(cfg, val, make, ac.redftadap.lr_select, "redftadap")


def select_svr(cfg: DictConfig, estimator, val) -> tuple[dict, dict]:
    """SVRAdap's ``C`` and gamma factor chosen on the validation subjects at each protocol n >= 2.

    Grid ``adaptation.svradap.C_select`` x ``gamma_factor_select`` (factors of scikit-learn's ``scale``),
    ``adaptation.ftadap.select_rounds`` rounds; a best gamma factor at an end of its grid extends the grid
    by a decade past it (``gamma_extend`` times at most); returns ``({n: (C, gamma_factor)}, metrics)`` with
    ``svradap_n<n>_C``, ``svradap_n<n>_gamma_factor``, ``svradap_n<n>_select_val_deg`` and the grids.
    """
    sc = cfg.adaptation.svradap
    combos = [(float(c), float(g)) for c in sc.C_select for g in sc.gamma_factor_select]
    if not combos:
        raise ConfigError("adaptation.svradap.C_select", "C_select and gamma_factor_select must not be empty")
    chosen, m = {}, {"svradap_C_grid": [c for c in map(float, sc.C_select)],
                     "svradap_gamma_factor_grid": [g for g in map(float, sc.gamma_factor_select)]}
    rounds, seed = int(cfg.adaptation.ftadap.select_rounds), int(cfg.adaptation.seed) + 3000
    make = lambda cg: SVRAdap(estimator, C=cg[0], epsilon=sc.epsilon, gamma_factor=cg[1])  # noqa: E731
    for n in sorted({int(v) for v in cfg.adaptation.ns if int(v) >= SVRAdap.min_references}):
        errs = dict(zip(combos, _grid_errors(val, make, combos, n, rounds, seed)))
        gammas = sorted({g for _, g in combos})
        for _ in range(int(sc.gamma_extend)):  # the best gamma factor at an end: one more decade
            best = min(errs, key=errs.get)
            if len(gammas) < 2 or gammas[0] < best[1] < gammas[-1]:
                break
            g = best[1] / 10 if best[1] == gammas[0] else best[1] * 10
            gammas = sorted(gammas + [g])
            new = [(c, g) for c in sorted({c for c, _ in errs})]
            errs.update(zip(new, _grid_errors(val, make, new, n, rounds, seed)))
        best = min(errs, key=errs.get)
        chosen[n] = best
        m.update({f"svradap_n{n}_C": best[0], f"svradap_n{n}_gamma_factor": best[1],
                  f"svradap_n{n}_select_val_deg": errs[best], f"svradap_n{n}_gamma_factor_tried": gammas})
        log.info("SVRAdap at n = %d on the validation subjects: %s -> %s", n, errs, best)
    return chosen, m


def method_factories(cfg: DictConfig, estimator, redirector, redirector_noda, diffnet, t: int | None = None,
                     ft_lr: float | None = None, red_lr: float | None = None, svr_by_n: dict | None = None) -> dict:
    """``{name: factory(seed) -> Adapter}`` for the methods named in ``adaptation.methods``."""
    ac = cfg.adaptation
    dg = dg_range(**ac.dg)
    t = int(ac.t if t is None else t)
    ft = dict(lr=float(ac.ftadap.lr if ft_lr is None else ft_lr), momentum=float(ac.ftadap.momentum))
    red = dict(t=t, epochs_mixed=int(ac.redftadap.epochs_mixed), epochs_original=int(ac.redftadap.epochs_original),
               **(ft if red_lr is None else dict(ft, lr=float(red_lr))))
    all_f = {
        "linadap": lambda s: M.LinAdap(estimator, ridge=ac.linadap.ridge),
        "svradap": lambda s: M.SVRAdap(estimator, C=ac.svradap.C, epsilon=ac.svradap.epsilon,
                                       gamma_factor=ac.svradap.gamma_factor, by_n=svr_by_n),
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


def _write_rows(path: Path, rows: list[dict], fields: list[str]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def _write_per_subject(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["method", "n", "subject", "error_deg"])
        w.writeheader()
        w.writerows(rows)


def evaluate_adaptation(cfg: DictConfig, writer: ResultsWriter) -> dict:
    ac = cfg.adaptation
    ns = [int(n) for n in ac.ns]  # each in range (AdaptationConfig); at least one
    if not ns:
        raise ConfigError("adaptation.ns", "must list at least one reference count, got []")
    metrics: dict = {"adaptation_config": OmegaConf.to_yaml(ac).strip().replace("\n", "; "), "commit": git_commit()}
    store = ComponentStore(ac.components_dir, enabled=bool(ac.reuse_components), run_dir=writer.run_dir)
    module, datamodule, m = train_estimator(cfg, writer, store)
    estimator = module.net.eval()
    estimator.estimator_key = getattr(module, "estimator_key", None)
    metrics.update(m)
    metrics["data_fingerprint"] = str(datamodule.samples.meta.get("fingerprint") or datamodule.samples.meta.get("cache", ""))
    names = set(ac.methods)
    red_noda = red_da = diffnet = None
    if names & {"redftadap", "redftadap_noda"}:
        red_noda, m, _ = pretrain_redirection(cfg, writer, store)
        metrics.update(m)
        red_da = red_noda
        if cfg.redirection.domain_adaptation.enabled:
            red_da, m = adapt_redirection(cfg, writer, red_noda, estimator, datamodule, store)
            metrics.update(m)
        nets = {"before_da": red_noda} | ({"after_da": red_da} if red_da is not red_noda else {})
        metrics.update(redirection_achieved(cfg, writer, nets, estimator, datamodule.splits["test"]))
        save_redirection_grid(writer, red_da, datamodule.splits["test"], "redirection_grid")
        save_redirection_grid(writer, red_noda, datamodule.splits["test"], "redirection_grid_noda")
    if "diffnet" in names:
        diffnet, m = train_diffnet(cfg, writer, estimator, datamodule, store)
        metrics.update(m)
    split = str(ac.protocol_split)  # val: the protocol on the validation subjects (hparams_search=adaptation_lr)
    test = datamodule.splits[split]
    if not len(test):
        raise ConfigError("adaptation.protocol_split", f"the {split} split has no subjects (data.val_subjects)")
    ft_lr = float(ac.ftadap.lr)
    if ac.ftadap.lr_select:
        if not len(datamodule.splits["val"]):
            raise ConfigError("adaptation.ftadap.lr_select", "needs validation subjects (data.val_subjects > 0)")
        sel = _stored(store, "ftadap_lr", {"ftadap": ac.ftadap, "n": max(ns), "seed": ac.seed},
                      lambda: select_ft_lr(cfg, estimator, datamodule.splits["val"]), _json_saver("ftadap_lr.json"),
                      _json_loader("ftadap_lr.json"), SELECT_CODE, [estimator.estimator_key])
        ft_lr, m = float(sel[0]), sel[1]
        metrics.update(m)
    metrics["ftadap_lr"] = ft_lr
    red_lr = ft_lr
    if ac.redftadap.lr_select and names & {"redftadap", "redftadap_noda"} and len(datamodule.splits["val"]):
        red_lr, m = select_redftadap_lr(cfg, estimator, red_da, datamodule.splits["val"])
        metrics.update(m)
    metrics["redftadap_lr"] = red_lr
    svr_by_n = None
    if "svradap" in names and ac.svradap.C_select and len(datamodule.splits["val"]):
        def svr():
            chosen, mm = select_svr(cfg, estimator, datamodule.splits["val"])
            return [[n, c, g] for n, (c, g) in sorted(chosen.items())], mm

        sel, m = _stored(store, "svradap_select", {"svradap": ac.svradap, "ns": ns, "seed": ac.seed,
                                                   "rounds": ac.ftadap.select_rounds}, svr,
                         _json_saver("svradap.json"), _json_loader("svradap.json"), SELECT_CODE,
                         [estimator.estimator_key])
        svr_by_n = {int(n): (float(c), float(g)) for n, c, g in sel}
        metrics.update(m)
    factories = method_factories(cfg, estimator, red_da, red_noda, diffnet, ft_lr=ft_lr, red_lr=red_lr,
                                 svr_by_n=svr_by_n)
    res = run_protocol(test, factories, ns=ns, rounds=int(ac.rounds), seed=int(ac.seed))
    if split == "val":  # what a search minimises; never the test subjects
        metrics.update(res.metrics("val/"))
        metrics["val/adapted_error_deg"] = float(np.nanmean([res.mean(m, max(ns)) for m in factories]))
    else:
        metrics.update(res.metrics())
        metrics.update(res.paired_metrics())
    metrics["num_protocol_subjects"] = len(res.subjects)
    metrics.update(store.record)
    _write_rows(Path(writer.run_dir) / "per_round.csv", res.round_rows(), ["method", "n", "subject", "round", "error_deg"])
    if {"redftadap", "ftadap", "diffnet"} <= names:
        for n in ns:
            metrics[f"redftadap_improved_share_n{n}"] = res.improved_share(n)
    rows = res.rows()
    writer.write_metrics(metrics, tensorboard=False)
    if ac.t_curve:
        metrics.update(_t_curve(cfg, writer, estimator, red_da, test, rows, ft_lr, red_lr))
    _write_per_subject(Path(writer.run_dir) / "per_subject.csv", rows)
    return metrics


def _t_curve(cfg, writer, estimator, redirector, test, rows, ft_lr, red_lr=None) -> dict:
    """RedFTAdap at n = max(ns) for every t of ``adaptation.t_curve`` on paired draws (thesis Fig. 6.6)."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ac = cfg.adaptation
    n = max(int(v) for v in ac.ns)
    ts = [int(t) for t in ac.t_curve]
    factories = {f"t{t}": method_factories(cfg, estimator, redirector, redirector, None, t=t, ft_lr=ft_lr,
                                           red_lr=red_lr)["redftadap"]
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
