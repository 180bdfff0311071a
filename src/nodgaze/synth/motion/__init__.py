"""Synthetic conversation head motion with annotated nods and shakes (SPEC §7; thesis §4)."""

from nodgaze.synth.motion.conversation import (ConversationSequence, MotionConfig, TrackerNoise, cached_dataset,
                                               generate_conversation, generate_dataset, motion_config_from_dict,
                                               write_dataset)

__all__ = ["ConversationSequence", "MotionConfig", "TrackerNoise", "cached_dataset", "generate_conversation",
           "generate_dataset", "motion_config_from_dict", "write_dataset"]
