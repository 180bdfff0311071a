"""python train.py [experiment=NAME] [key=value ...] — thin Hydra shim; the work is in nodgaze."""

import os
from pathlib import Path

os.environ.setdefault("PROJECT_ROOT", str(Path(__file__).resolve().parent))

import hydra  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from nodgaze.configs import register_configs  # noqa: E402

register_configs()  # the typed schemas the YAML groups extend (nodgaze/configs.py)


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig) -> float | None:
    from nodgaze.core.runner import run_task

    metrics = run_task(cfg, cfg.task.fn)
    # returned for Hydra sweepers that optimise a metric
    value = metrics.get(cfg.get("optimized_metric", ""))
    return float(value) if isinstance(value, (int, float)) else None


if __name__ == "__main__":
    from nodgaze.core.runner import cli

    cli(main)  # a value Hydra refuses while composing: one line, exit 2, like every config error
