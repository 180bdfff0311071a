"""Bottom-layer helpers shared by every part: errors, the gaze sample container, the results writer."""

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.samples import GazeSamples

__all__ = ["ConfigError", "DataError", "GazeSamples"]
