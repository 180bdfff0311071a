"""The typed config schemas, registered in Hydra's ConfigStore (called by ``train.py``, ``evaluate.py``
and the tests before Hydra composes).

A YAML file of a group extends its schema (``defaults: [<schema>, _self_]``), so the defaults live in
the dataclass only and a wrong key or a value of the wrong type fails when the job starts, with the
full config path and, for a choice, the allowed values.

| group | schema | dataclass |
| --- | --- | --- |
| ``headpose`` | ``tracker_schema`` | :class:`nodgaze.headpose.tracker.TrackerConfig` |
| ``data`` | ``rgbd_synthetic_schema`` | :class:`nodgaze.headpose.io.sequences.SyntheticSequences` |
| ``data`` | ``biwi_schema`` | :class:`nodgaze.headpose.io.sequences.BiwiSequences` |
| ``data`` | ``rgbd_folder_schema`` | :class:`nodgaze.headpose.io.sequences.RGBDFolderSequences` |
| ``eyes`` | ``eye_set_schema`` | :class:`nodgaze.synth.eyes.tasks.EyeSetConfig` |
| ``analysis`` | ``analysis_schema`` | :class:`nodgaze.analysis.config.AnalysisConfig` |
"""

from __future__ import annotations

__all__ = ["register_configs"]

_DONE = False


def register_configs() -> None:
    """Store every schema once per process (idempotent)."""
    global _DONE
    if _DONE:
        return
    import warnings

    from hydra.core.config_store import ConfigStore

    # conf/hydra/launcher/{joblib,submitit_slurm,submitit_local}.yaml give the launcher plugins' options this
    # project's defaults and are validated against the plugins' schemas of the same names (typos fail at
    # start); Hydra 1.3 warns on every such match
    warnings.filterwarnings("ignore", message=r"\s*'hydra/launcher/\w+' is validated against ConfigStore schema",
                            category=UserWarning)

    from nodgaze.analysis.config import AnalysisConfig
    from nodgaze.headpose.io.sequences import BiwiSequences, RGBDFolderSequences, SyntheticSequences
    from nodgaze.headpose.tracker import TrackerConfig
    from nodgaze.synth.eyes.tasks import EyeSetConfig

    cs = ConfigStore.instance()
    cs.store(group="headpose", name="tracker_schema", node=TrackerConfig)
    cs.store(group="data", name="rgbd_synthetic_schema", node=SyntheticSequences)
    cs.store(group="data", name="biwi_schema", node=BiwiSequences)
    cs.store(group="data", name="rgbd_folder_schema", node=RGBDFolderSequences)
    cs.store(group="eyes", name="eye_set_schema", node=EyeSetConfig)
    cs.store(group="analysis", name="analysis_schema", node=AnalysisConfig)
    _DONE = True
