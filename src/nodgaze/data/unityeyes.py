"""UnityEyes renders (Wood et al. 2016; thesis §2.3.4, §5.6.4): the auxiliary synthetic set, any image size.

Format::

    <root>/imgs/N.jpg + <root>/imgs/N.json     (or the pairs directly in <root>), N = 1, 2, ...

The JSON is read by the project's one UnityEyes parser
(:func:`nodgaze.eyes.unityeyes_json.read_unityeyes_json`, exact format and docs/conventions.md conversions:
look_vec with y flipped, head_pose camera Euler angles -> head pitch/yaw, 2D landmarks with y from the
bottom), the eye crop by the project's one crop function (:func:`nodgaze.eyes.crop.crop_eye`,
centred between the corners 0 and 8 of the 16 interior-margin landmarks, eye width half the crop width).

- Evaluation: ``jitter=None``, one fixed crop per image. Training (§5.6.4, "random cropping centers and
  sizes"): ``jitter=(center, scale)`` and ``crops_per_image`` crops per image, drawn from
  ``numpy.random.default_rng([seed, N])`` so that the cached set is deterministic.
- Landmarks: the 16 lid landmarks + the iris centre (mean of the 32 limbus points), in crop pixels;
  ``has_landmarks`` True, so the landmark loss applies (§5.6.4).
- Subjects: UnityEyes draws a new eye region each image; the skin texture (``f01`` ... ``m15``, 20 people)
  is the closest thing to an identity and names the subject.
- The ``unityeyes2`` fork JSON has only the gaze (and an undocumented 3D iris centre): the crop is then
  centred on the image centre (UnityEyes aims its camera at the eyeball centre) with an eye width of
  ``fallback_eye_width`` x the image width; landmarks NaN; head pose unknown (NaN).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.data.common import EYE_HW, SampleCollector, read_image, require_dir
from nodgaze.core.constraints import SEED, constrain
from nodgaze.eyes.crop import crop_eye
from nodgaze.eyes.unityeyes_json import read_unityeyes_json

LAYOUT = """\
<root>/imgs/1.jpg, <root>/imgs/1.json, 2.jpg, 2.json, ...   (UnityEyes output; any image size)
(or the N.jpg + N.json pairs directly in <root>)"""


def _pairs(root: Path) -> list[tuple[Path, Path]]:
    folder = root / "imgs" if (root / "imgs").is_dir() else root
    out = []
    for js in folder.glob("*.json"):
        if re.fullmatch(r"\d+", js.stem):
            img = next((js.with_suffix(e) for e in (".jpg", ".png", ".jpeg") if js.with_suffix(e).is_file()), None)
            out.append((js, img))
    return sorted(out, key=lambda p: int(p[0].stem))


@constrain(seed=SEED)
def read_unityeyes(root, jitter=None, crops_per_image: int = 1, seed: int = 0, color: bool = False,
                   fallback_eye_width: float = 0.45, max_images: int | None = None, on_error: str = "raise"):
    """Read UnityEyes ``N.jpg`` + ``N.json`` pairs as 36x60 eye crops with landmarks (module docstring)."""
    root = Path(root)
    require_dir(root, "UnityEyes", LAYOUT)
    if int(crops_per_image) < 1:
        raise ConfigError("data.crops_per_image", f"must be >= 1, got {crops_per_image}")
    if jitter is None and int(crops_per_image) != 1:
        raise ConfigError("data.crops_per_image", "several crops per image need a random crop (data.jitter)")
    if jitter is not None:
        jitter = [float(v) for v in ([jitter, jitter] if np.isscalar(jitter) else jitter)]
    pairs = _pairs(root)
    if not pairs:
        raise DataError(root, f"no UnityEyes N.json files. Expected layout:\n{LAYOUT}")
    if max_images is not None:
        pairs = pairs[:int(max_images)]
    col = SampleCollector(on_error=on_error)
    for js, img_path in pairs:
        col.add_source(js)
        n = int(js.stem)
        try:
            if img_path is None:
                raise DataError(js, f"no image {js.stem}.jpg next to it")
            col.add_source(img_path)
            image = read_image(img_path, gray=not color)
            rec = read_unityeyes_json(js, image_height=image.shape[0])
            if rec.look_vec is None:
                raise DataError(js, "no look_vec (eye_details.look_vec or ground_truth.gaze_vec)")
            lm = rec.landmarks17
            if lm is not None:
                h, w = image.shape[:2]
                if not np.all((lm >= 0) & (lm <= (w, h))):  # also bounds the crop's border padding
                    raise DataError(js, f"a landmark lies outside the {w}x{h} image {img_path.name}")
                if np.hypot(*(lm[0] - lm[8])) < 1.0:
                    raise DataError(js, "the eye corners (interior_margin_2d 0 and 8) coincide")
        except DataError as e:
            col.fail(e, count=int(crops_per_image))
            continue
        gaze = rec.gaze
        head = rec.head if rec.head is not None else np.full(2, np.nan)
        if lm is None:  # unityeyes2: corners stand-ins around the image centre (module docstring)
            h, w = image.shape[:2]
            half = 0.5 * fallback_eye_width * w
            lm_in, corners, keep = np.array([[w / 2 - half, h / 2], [w / 2 + half, h / 2]]), (0, 1), False
        else:
            lm_in, corners, keep = lm, (0, 8), True
        subject = (rec.skin_texture or "unityeyes").replace("_color", "")
        rng = np.random.default_rng([int(seed), n])
        for _ in range(int(crops_per_image)):
            crop, lm_crop = crop_eye(image, lm_in, out_hw=EYE_HW, jitter=jitter, rng=rng, corners=corners)
            col.add(crop, gaze, head, subject=subject, landmarks=lm_crop if keep else None)
    return col.build("unityeyes", EYE_HW, f" under {root}", root=str(root), crops_per_image=int(crops_per_image),
                     jitter="none" if jitter is None else ",".join(map(str, jitter)))
