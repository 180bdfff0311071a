"""The training source of the analysis gaze model (``data=analysis_eyes``): several cached analysis-like
eye sets (:mod:`nodgaze.analysis.gazeset`), one per block of persons, concatenated — so a larger set
reuses the blocks already rendered (each block is one cache entry)."""

from __future__ import annotations

from typing import Sequence

from nodgaze.analysis.gazeset import analysis_eye_samples

from nodgaze.core.errors import ConfigError

from nodgaze.core.samples import GazeSamples

__all__ = ["analysis_eye_sets"]


def analysis_eye_sets(seeds: Sequence[int] = (100, 148), num_subjects: int = 48, samples_per_subject: int = 160,
                      distance_mm=(400.0, 900.0), corner_noise_mm: float = 1.5, rotation_noise_deg: float = 1.5,
                      context: str = "face", shared_dir: str | None = None, cache_dir: str | None = None, workers: int = 1):
    """``num_subjects`` persons from each of ``seeds`` (persons ``seed .. seed + num_subjects - 1``; the blocks
    must not overlap) as one :class:`~nodgaze.core.GazeSamples` (subject names ``analysis<seed>``)."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ConfigError("data.source.seeds", "needs at least one seed")
    spans = sorted((s, s + int(num_subjects)) for s in seeds)
    for (a0, a1), (b0, _) in zip(spans, spans[1:]):
        if b0 < a1:
            raise ConfigError("data.source.seeds", f"person blocks of {num_subjects} from seeds {a0} and {b0} overlap")
    if min(seeds) < 100:
        raise ConfigError("data.source.seeds", "seeds below 100 are the embedded conversations' persons (test data)")
    parts = [analysis_eye_samples(num_subjects=num_subjects, samples_per_subject=samples_per_subject, seed=s,
                                  distance_mm=distance_mm, corner_noise_mm=corner_noise_mm,
                                  rotation_noise_deg=rotation_noise_deg, context=context, shared_dir=shared_dir, cache_dir=cache_dir,
                                  workers=workers) for s in seeds]
    out = GazeSamples.concatenate(parts) if len(parts) > 1 else parts[0]
    out.meta.update({"source": "analysis_eye_sets", "seeds": ",".join(map(str, seeds))})
    return out
