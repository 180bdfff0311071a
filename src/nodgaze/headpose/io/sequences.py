"""Where HeadFusion's sequences come from: one typed config per source, built from ``cfg.data``.

``conf/data/{rgbd_synthetic,biwi,rgbd_folder}.yaml`` extend the schemas below (registered in Hydra's
ConfigStore by :mod:`nodgaze.configs`), so every default lives here; ``hydra.utils.instantiate(cfg.data)``
gives the source object and :meth:`SequenceSource.load` the sequences:

- :class:`SyntheticSequences` — the embedded generator (:mod:`nodgaze.synth.rgbd`), cached under ``root``;
- :class:`BiwiSequences` — the BIWI Kinect Head Pose Database (:mod:`nodgaze.headpose.io.biwi`);
- :class:`RGBDFolderSequences` — generic RGB-D folders (:mod:`nodgaze.headpose.io.rgbd_folder`).

``root`` is one sequence folder or a folder of them; ``sequences`` picks folders by name (null = all);
``sequence_index`` keeps only the i-th of them (sorted by name), so that a sweep runs one sequence per job
(``-m data.sequence_index=0,1,2 hydra/launcher=joblib``, docs/scaling.md); ``max_frames`` trims each sequence.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import ClassVar, List, Optional

from hydra.utils import instantiate

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.paths import resolve_shared_dir
from nodgaze.headpose.io.biwi import read_biwi_sequence
from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder
from nodgaze.headpose.types import RGBDSequence
from nodgaze.synth.rgbd import ensure_synthetic_sequences
from nodgaze.synth.rgbd.generator import RGBDSynthConfig

__all__ = ["SequenceSource", "SyntheticSequences", "BiwiSequences", "RGBDFolderSequences", "sequence_dirs",
           "sequence_source", "load_sequences"]


def sequence_dirs(root: Path, marker: str, names=None) -> list[Path]:
    """``root`` itself if it holds ``marker``, else its sub-folders that do; ``names`` filters them."""
    if not root.is_dir():
        raise DataError(root, "data root not found")
    if (root / marker).is_file():
        dirs = [root]
    else:
        dirs = sorted(p for p in root.iterdir() if p.is_dir() and (p / marker).is_file())
    if names:
        want = [str(n) for n in names]
        dirs = [d for d in dirs if d.name in want]
        missing = sorted(set(want) - {d.name for d in dirs})
        if missing:
            raise DataError(root, f"sequence(s) not found: {', '.join(missing)}")
    if not dirs:
        raise DataError(root, f"no sequence folders (a folder with {marker}) here")
    return dirs


@dataclass
class SequenceSource:
    """What every source has (module docstring)."""

    root: str = "???"
    sequences: Optional[List[str]] = None  # null = all; or folder names, e.g. [00_speech]
    max_frames: Optional[int] = None  # trim each sequence (tests, quick looks)
    sequence_index: Optional[int] = None  # only the i-th sequence (sorted by name): one sequence per sweep job
    name: ClassVar[str] = ""
    marker: ClassVar[str] = "intrinsics.yaml"  # the file that makes a folder a sequence

    def read(self, folder: Path) -> RGBDSequence:
        return read_rgbd_folder(folder, max_frames=self.max_frames)

    def pick(self, dirs: list[Path]) -> list[Path]:
        """``dirs`` (sorted) or, with ``sequence_index``, the one at that index."""
        if self.sequence_index is None:
            return dirs

        i = self.sequence_index
        if not 0 <= i < len(dirs):
            raise ConfigError("data.sequence_index", f"must be in 0..{len(dirs) - 1} ({len(dirs)} sequences: "
                                                     f"{', '.join(d.name for d in dirs)}), got {i}")
        return [sorted(dirs, key=lambda d: d.name)[i]]

    def load(self, shared_dir: str | Path | None = None) -> list[RGBDSequence]:
        return [self.read(d) for d in self.pick(sequence_dirs(Path(str(self.root)), self.marker, self.sequences))]


@dataclass
class BiwiSequences(SequenceSource):
    """BIWI: ``root`` = the ``hpdb`` folder (sequences 01..24) or one sequence folder; rotation-only
    evaluation (the head-frame alignment protocol of :mod:`nodgaze.headpose.io.biwi`)."""

    _target_: str = "nodgaze.headpose.io.sequences.BiwiSequences"
    name: ClassVar[str] = "biwi"
    marker: ClassVar[str] = "depth.cal"

    def read(self, folder: Path) -> RGBDSequence:
        return read_biwi_sequence(folder, max_frames=self.max_frames)


@dataclass
class RGBDFolderSequences(SequenceSource):
    """Generic RGB-D folders (layout in :mod:`nodgaze.headpose.io.rgbd_folder` and docs/headpose.md)."""

    _target_: str = "nodgaze.headpose.io.sequences.RGBDFolderSequences"
    name: ClassVar[str] = "rgbd_folder"


@dataclass
class SyntheticSequences(RGBDSynthConfig, SequenceSource):
    """The embedded synthetic RGB-D head sequences (SFM identity + expression, skull and hair, torso,
    hand occlusions, speech, Kinect-like depth), generated once and cached under ``root``
    (``root/rgbd_synthetic/<key>/``); the generator's fields are those of
    :class:`~nodgaze.synth.rgbd.generator.RGBDSynthConfig`."""

    _target_: str = "nodgaze.headpose.io.sequences.SyntheticSequences"
    name: ClassVar[str] = "synthetic"

    def synth_config(self) -> RGBDSynthConfig:
        kw = {f.name: getattr(self, f.name) for f in fields(RGBDSynthConfig)}
        kw["scripts"] = tuple(str(s) for s in kw["scripts"])
        return RGBDSynthConfig(**kw)

    def load(self, shared_dir=None) -> list[RGBDSequence]:
        dirs = ensure_synthetic_sequences(Path(str(self.root)), str(resolve_shared_dir(shared_dir)), self.synth_config())
        if self.sequences:
            dirs = [d for d in dirs if d.name in [str(n) for n in self.sequences]]
        return [self.read(d) for d in self.pick(dirs)]


SOURCES = (SyntheticSequences, BiwiSequences, RGBDFolderSequences)


def sequence_source(data_cfg) -> SequenceSource:
    """The source object of ``cfg.data`` (``hydra.utils.instantiate`` of its ``_target_``)."""
    target = data_cfg.get("_target_") if hasattr(data_cfg, "get") else None
    allowed = [f"{c.__module__}.{c.__name__}" for c in SOURCES]
    if target not in allowed:
        raise ConfigError("data._target_", f"a HeadFusion task needs a sequence source ({', '.join(allowed)}), "
                                           f"got {target!r} (data=rgbd_synthetic | biwi | rgbd_folder)")
    src = instantiate(data_cfg, _convert_="all")
    if src.root in (None, "", "???"):
        raise ConfigError("data.root", "no data root given")
    return src


def load_sequences(data_cfg, shared_dir: str | Path | None = None) -> list[RGBDSequence]:
    """The sequences of ``cfg.data`` (module docstring)."""
    return sequence_source(data_cfg).load(shared_dir)
