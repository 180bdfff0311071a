"""The ``analysis`` config section (``conf/analysis/default.yaml`` selects it): every default lives here."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Optional

from nodgaze.synth.rgbd.conversation import ConversationConfig
from nodgaze.analysis.rgbpose import VIDEO_POSE, RGBFitConfig
from nodgaze.analysis.vfoa import VFOAConfig
from nodgaze.core.config import structured_config
from nodgaze.core.constraints import Interval, Options
from nodgaze.core.errors import ConfigError

__all__ = ["CameraConfig", "SessionAnalysisConfig", "AnalysisConfig", "analysis_config", "EYE_CORNERS", "VIDEO_MODES"]

EYE_CORNERS = ("detected", "model")
VIDEO_MODES = ("inline", "after")  # analysis.video_mode (nodgaze.analysis.video)


@dataclass
class CameraConfig:
    """Intrinsics of a video file's camera (pixels); ``fx: null`` = focal length equal to the image width,
    principal point at the image centre (a ~53° horizontal field of view, a typical webcam)."""

    fx: Optional[float] = None
    fy: Optional[float] = None
    cx: Optional[float] = None
    cy: Optional[float] = None


@dataclass
class SessionAnalysisConfig:
    """A session folder (``input=`` a folder with ``session.yaml``; docs/analysis.md, "Sessions")."""

    jobs: Optional[int] = None  # participants analysed at once, in processes (joblib); null = min(participants, CPUs)
    only: Optional[str] = None  # analyse this participant only, into participants/<name>/ (one job of a cluster multirun)
    participants_dir: Optional[str] = None  # merge only: the participants/<name>/ results of earlier runs are read from here
    video_grid: bool = True  # session_grid.mp4: all views tiled with the VFOA drawn
    vfoa: VFOAConfig = field(default_factory=VFOAConfig)

    def __post_init__(self):
        if self.jobs is not None and self.jobs < 1:
            raise ConfigError("analysis.session.jobs", f"must be >= 1 or null, got {self.jobs}")


@dataclass
class AnalysisConfig:
    gaze_model: Optional[str] = None  # a gaze checkpoint (nodgaze.gaze.load); null = the shipped CLGM
    nod_model: Optional[str] = None  # a nod model file (.skops); null = the shipped nod_default.skops
    max_frames: Optional[int] = None  # analyse the first N frames only
    fps: Optional[float] = None  # a video's frame rate when its container does not say (null = the file's)
    camera: CameraConfig = field(default_factory=CameraConfig)
    rgb_max_rms_px: float = 8.0  # RGB-only pose: landmark reprojection RMS above which a frame is lost
    # a video's head pose (docs/analysis.md, "RGB only"): identity_fit = the person's 3DMM fitted with eos over
    # keyframes, smoothed, failure detection (rgb_fit); mean_face_pnp = PnP of the SFM mean face (the contrast)
    video_pose: str = "identity_fit"
    # a video with head-pose truth (<stem>.pose.csv): also run the other backend on the same detections and
    # write its errors as contrast_<backend>/pose_* (no second detection pass)
    video_pose_contrast: bool = True
    rgb_fit: RGBFitConfig = field(default_factory=RGBFitConfig)
    video: bool = True  # the annotated MP4
    video_every: int = 1  # every N-th frame in the MP4
    # inline: the MP4 written during the frame loop from the frames it decoded, each frame once its gaze and its
    # nod / shake labels are final (130-165 frames later measured; docs/analysis.md "The video during the frame loop");
    # after: a second pass after the loop reads every frame again (also the fallback of inline)
    video_mode: str = "inline"
    # inline: the RGB images waiting for their gaze and labels are held up to this many MB (~0.9 MB a 640x480
    # frame); beyond it the rest of the video is written after the loop
    video_buffer_mb: float = 256.0
    # eye crops put through the gaze model at once (memory bounded; a frame's gaze, and so its picture in the
    # inline video, waits until its batch is full)
    gaze_batch: int = 256
    snapshot_frame: Optional[int] = None  # the frame saved as analysis_frame.png (null: inside the first nod)
    flush_every: int = 25  # the pose CSV is appended every N frames (a failure keeps the frames done)
    progress: bool = True  # a progress bar on the console
    # where the eye crops sit (docs/analysis.md, "Gaze"): "detected" = the person's own corners measured by the
    # landmark detector (headpose.detector), lifted into the head frame, running median of one detection every
    # eye_corner_every tracked frames (HeadFusion only; the 3DMM's until the first); "model" = the tracked
    # 3DMM's eye corners as fitted (3-5 px off on a head outside the SFM span)
    eye_corners: str = "detected"
    eye_corner_every: int = 5
    # the detections stop once this many were accepted (a person's corners are fixed in the head frame): no
    # landmark detection on the rest of a long recording; 0 = never stop. 10: on 9 persons the gaze error with
    # 10, 20, 30 or 60 is not distinguishable (paired difference to 60: +0.0 +- 0.4 deg) at a sixth of 60's
    # detections (docs/analysis.md "Speed", the calibration's cost against its benefit)
    eye_corner_samples: int = 10
    # ... or once the calibration has converged: the running median's standard error (the largest of the four
    # corners', in image px at the corner's depth) at most this, over at least eye_corner_min_samples accepted
    # detections (null = the count alone; docs/analysis.md "Speed")
    eye_corner_stop_se_px: Optional[float] = None
    eye_corner_min_samples: int = 10
    # where the landmark detector looks for the corners on a tracked frame: "detect" = dlib's face detector
    # first (the default: with eye_corner_samples a long recording stops detecting after ~300 tracked frames
    # anyway); "tracked" = dlib's shape predictor alone in the box placed from the tracked landmarks (no face
    # search; measured on the session's p1: CPU per frame 49 ms against 70, but the gaze error 9.0 deg against 7.6)
    eye_corner_box: str = "detect"
    # the corner detections run in a worker thread beside the frame loop (dlib releases the GIL); each frame's
    # eye crops wait until the detections asked for up to that frame are in, so the results are the same as
    # with the detections in the loop (docs/analysis.md "Speed"); false = in the loop's thread
    eye_corner_thread: bool = True
    # dlib's upsampling passes for the corner detections' face search (null = headpose.dlib_upsample); a search
    # that finds no face is repeated at headpose.dlib_upsample (0 finds faces down to ~80 px at a quarter of
    # the cost of 1; docs/analysis.md "Speed")
    eye_corner_upsample: Optional[int] = None
    conversation: ConversationConfig = field(default_factory=ConversationConfig)  # the embedded input
    session: SessionAnalysisConfig = field(default_factory=SessionAnalysisConfig)

    _parameter_constraints: ClassVar[dict] = {"video_mode": Options(VIDEO_MODES), "video_buffer_mb": Interval(1, 1e6),
                                              "gaze_batch": Interval(1, 1_000_000, integer=True)}

    def __post_init__(self):
        if self.video_pose not in VIDEO_POSE:
            raise ConfigError("analysis.video_pose", f"must be one of {', '.join(VIDEO_POSE)}, got {self.video_pose!r}")
        if self.video_every < 1:
            raise ConfigError("analysis.video_every", f"must be >= 1, got {self.video_every}")
        if self.eye_corners not in EYE_CORNERS:
            raise ConfigError("analysis.eye_corners", f"must be one of {', '.join(EYE_CORNERS)}, got {self.eye_corners!r}")
        if self.eye_corner_every < 1:
            raise ConfigError("analysis.eye_corner_every", f"must be >= 1, got {self.eye_corner_every}")
        if self.eye_corner_box not in ("tracked", "detect"):
            raise ConfigError("analysis.eye_corner_box", f"must be tracked or detect, got {self.eye_corner_box!r}")
        if self.eye_corner_upsample is not None and not 0 <= self.eye_corner_upsample <= 3:
            raise ConfigError("analysis.eye_corner_upsample", f"must be 0..3 or null, got {self.eye_corner_upsample}")
        if self.eye_corner_stop_se_px is not None and not 0 < self.eye_corner_stop_se_px < 100:
            raise ConfigError("analysis.eye_corner_stop_se_px", f"must be in (0, 100) px or null, got {self.eye_corner_stop_se_px}")
        if self.eye_corner_min_samples < 3:
            raise ConfigError("analysis.eye_corner_min_samples", f"must be >= 3, got {self.eye_corner_min_samples}")
        if self.eye_corner_samples < 0:
            raise ConfigError("analysis.eye_corner_samples", f"must be >= 0, got {self.eye_corner_samples}")
        if self.max_frames is not None and self.max_frames < 1:
            raise ConfigError("analysis.max_frames", f"must be >= 1 or null, got {self.max_frames}")
        if self.conversation.identity not in ("out_of_model", "in_model"):
            raise ConfigError("analysis.conversation.identity",
                              f"must be out_of_model or in_model, got {self.conversation.identity!r}")
        if self.conversation.duration_s < 10 or self.conversation.fps <= 0:
            # the motion generator's slow look-around (0.1-0.15 Hz) is undefined on shorter sequences
            raise ConfigError("analysis.conversation", f"duration_s must be >= 10 and fps > 0, got "
                                                       f"{self.conversation.duration_s} s at {self.conversation.fps} fps")


def analysis_config(cfg=None) -> AnalysisConfig:
    """:class:`AnalysisConfig` from the ``analysis`` section; a wrong key or type names ``analysis.<key>``."""
    return structured_config(AnalysisConfig, cfg, "analysis")
