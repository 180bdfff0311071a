"""python analyze.py [input=PATH] [key=value ...] — a recording -> timeline of head pose, nods, gaze (docs/analysis.md).

Thin Hydra shim; the work is in nodgaze.analysis.tasks.analyze_recording. Without input= it analyses the
embedded synthetic RGB-D conversation and reports errors against its ground truth.
"""

import os
from pathlib import Path

os.environ.setdefault("PROJECT_ROOT", str(Path(__file__).resolve().parent))

import hydra  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from nodgaze.configs import register_configs  # noqa: E402

register_configs()  # the typed schemas the YAML groups extend (nodgaze/configs.py)


@hydra.main(version_base="1.3", config_path="conf", config_name="analyze")
def main(cfg: DictConfig) -> None:
    from nodgaze.core.runner import run_task

    run_task(cfg, cfg.task.fn)


if __name__ == "__main__":
    from nodgaze.core.runner import cli

    cli(main)  # a value Hydra refuses while composing: one line, exit 2, like every config error
