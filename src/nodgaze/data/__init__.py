"""Gaze datasets: exact-format readers, subject-aware protocols, Lightning DataModules (docs/datasets.md).

Readers (each returns :class:`~nodgaze.core.GazeSamples` in the conventions of docs/conventions.md; docs/datasets.md):
:func:`read_unityeyes`, :func:`read_mpiigaze`, :func:`read_utmultiview`, :func:`read_columbiagaze`,
:func:`read_eyediap`, :func:`read_gi4e`. :func:`load_dataset` runs one by name through the verified cache
under ``data/cache``. :class:`GazeDataModule` splits by subject (random, leave-one-subject-out, k-fold,
test-only; cross-session test sources) and builds mixed real + synthetic batches (thesis §5.6.4).
"""

from nodgaze.data.columbiagaze import read_columbiagaze
from nodgaze.data.datamodule import (GazeDataModule, GazeTorchDataset, MixedBatchSampler, protocol_test_names,
                                     refine_images, split_subjects)
from nodgaze.data.eyediap import read_eyediap
from nodgaze.data.gi4e import read_gi4e
from nodgaze.data.mpiigaze import read_mpiigaze
from nodgaze.data.sources import READERS, load_dataset
from nodgaze.data.unityeyes import read_unityeyes
from nodgaze.data.utmultiview import read_utmultiview

__all__ = ["GazeDataModule", "GazeTorchDataset", "MixedBatchSampler", "READERS", "load_dataset",
           "protocol_test_names", "read_columbiagaze", "read_eyediap", "read_gi4e", "read_mpiigaze",
           "read_unityeyes", "read_utmultiview", "refine_images", "split_subjects"]
