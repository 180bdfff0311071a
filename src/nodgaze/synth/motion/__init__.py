"""Synthetic conversation head motion with annotated nods and shakes (docs/nod.md; thesis §4)."""

from nodgaze.synth.motion.conversation import (ConversationSequence, MotionConfig, TrackerNoise, cached_dataset,
                                               generate_conversation, generate_dataset, motion_config_from_dict,
                                               noise_preset, write_dataset)
from nodgaze.synth.motion.noise_presets import DEFAULT_NOISE, NOISE_PRESETS

__all__ = ["ConversationSequence", "MotionConfig", "TrackerNoise", "cached_dataset", "generate_conversation",
           "generate_dataset", "motion_config_from_dict", "noise_preset", "write_dataset", "NOISE_PRESETS",
           "DEFAULT_NOISE"]
