"""Shared test fixtures: where ../shared is, a Hydra compose helper, and a video file's decoded frames."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# property tests draw the same examples on every run: CI never fails on a new random draw
settings.register_profile("nodgaze", derandomize=True, deadline=None, database=None)
settings.load_profile("nodgaze")

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("PROJECT_ROOT", str(ROOT))
# hypothesis keeps its files under outputs/ like everything else a run writes
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY", str(ROOT / "outputs" / "hypothesis"))
SHARED = Path(os.environ.get("NODGAZE_SHARED", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.fail(f"../shared not found at {SHARED}: the tests read the real models and fixtures from it")
    return SHARED


@pytest.fixture
def compose_cfg(tmp_path):
    """compose_cfg("train", ["experiment=..."]) -> a resolved DictConfig whose output_dir is tmp_path."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    from nodgaze.configs import register_configs

    register_configs()

    def _compose(config_name: str = "train", overrides: list[str] | None = None):
        GlobalHydra.instance().clear()
        with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
            cfg = compose(config_name=config_name, overrides=list(overrides or []), return_hydra_config=False)
        with open_dict(cfg):
            cfg.paths.output_dir = str(tmp_path)
            cfg.paths.log_dir = str(tmp_path / "logs")
        return cfg

    yield _compose
    GlobalHydra.instance().clear()


@pytest.fixture(scope="session")
def video_frames():
    """video_frames(path) -> every frame of a video file, decoded by OpenCV (BGR arrays, in order)."""
    import cv2

    def _read(path) -> list:
        cap = cv2.VideoCapture(str(path))
        out = []
        while True:
            ok, img = cap.read()
            if not ok:
                break
            out.append(img)
        cap.release()
        return out

    return _read
