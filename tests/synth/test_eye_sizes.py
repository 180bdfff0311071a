"""Per-person eye sizes of the physical person effects (docs/eyes.md "Person effects"): the eyeball radius
and the visible iris diameter are drawn from adult statistics and rendered geometrically — the rendered
iris grows as drawn, and a larger eyeball renders a larger eye — in both renderer backends."""

import numpy as np
import pytest

from nodgaze.synth.eyeimages.render import EyeParams, EyeRenderer, iris_size_for, limbus_diameter_mm
from nodgaze.synth.eyeimages.sampling import EYEBALL_RADIUS_MM, IRIS_DIAMETER_MM, draw_subjects


def _iris_width_px(r: EyeRenderer, p: EyeParams, box) -> int:
    """Width (pixels) of the dark run (iris + pupil) through the iris centre on its image row."""
    g = r.geometry(p)
    img = r.render_batch([p], [g], [box])[0].mean(-1)
    sx, sy = r.width / box[2], r.height / box[3]
    row = img[int(round((g.full_iris_center_2d[1] - box[1]) * sy))]
    dark = row < 0.75 * np.percentile(row, 95)  # the sclera is the bright part of the row
    lo = hi = int(round((g.full_iris_center_2d[0] - box[0]) * sx))
    assert dark[lo], "the iris centre is not dark"
    while lo > 0 and dark[lo - 1]:
        lo -= 1
    while hi < len(row) - 1 and dark[hi + 1]:
        hi += 1
    return hi - lo + 1


@pytest.fixture(scope="module", params=["compiled", "open3d"])
def renderer(request, shared_dir):
    return EyeRenderer(shared_dir, height=180, width=300, supersample=1, backend=request.param, antialias="uniform")


def test_rendered_iris_scales_as_drawn(renderer):
    a = renderer.assets
    base = dict(shape=a.coeff_mean.copy(), iris="brown", pupil_size=0.3, light_intensity=0.5, ambient=0.7)
    box = renderer.crop_box(renderer.geometry(EyeParams(**base)).full_landmarks_2d)  # one window for all
    small, large = 11.0, 12.6  # mm, the ends of the drawn range (11.8 ± 2 x 0.4)
    w_small = _iris_width_px(renderer, EyeParams(**base, iris_size=float(iris_size_for(a, small))), box)
    w_large = _iris_width_px(renderer, EyeParams(**base, iris_size=float(iris_size_for(a, large))), box)
    ratio = w_large / w_small
    print("iris width", w_small, "->", w_large, "px: ratio", ratio, "drawn", large / small)
    # the rendered width follows the drawn diameter (within 3%) and not the unchanged iris (ratio 1)
    assert abs(ratio - large / small) < 0.03 * large / small
    assert abs(ratio - 1.0) > 4 * abs(ratio - large / small)


def test_larger_eyeball_renders_larger(renderer):
    a = renderer.assets
    base = dict(shape=a.coeff_mean.copy(), iris="brown", pupil_size=0.3, light_intensity=0.5, ambient=0.7,
                iris_size=1.0)
    box = renderer.crop_box(renderer.geometry(EyeParams(**base)).full_landmarks_2d)
    w = {sc: _iris_width_px(renderer, EyeParams(**base, eye_scale=sc), box) for sc in (0.92, 1.08)}
    ratio = w[1.08] / w[0.92]
    print("iris width at eyeball scale 0.92 / 1.08:", w, "ratio", ratio, "scale ratio", 1.08 / 0.92)
    # the limbus is scaled with the globe (a little more in pixels: the larger globe's limbus is nearer)
    assert abs(ratio - 1.08 / 0.92) < 0.04 * 1.08 / 0.92
    assert ratio > 1.1


def test_drawn_sizes_follow_the_adult_statistics(shared_dir):
    from nodgaze.synth.eyeimages.assets import load_assets

    a = load_assets(shared_dir)
    subs = draw_subjects(400, seed=3, domain="real_like", assets=a, person_effects="physical")
    r = np.array([s.eyeball_radius_mm for s in subs])
    d = np.array([s.iris_diameter_mm for s in subs])
    (rm, rs), (dm, ds) = EYEBALL_RADIUS_MM, IRIS_DIAMETER_MM
    assert abs(r.mean() - rm) < 0.1 and abs(r.std() - rs) < 0.1 and r.min() >= rm - 2 * rs
    assert abs(d.mean() - dm) < 0.1 and abs(d.std() - ds) < 0.1 and d.max() <= dm + 2 * ds
    # the geometry renders the drawn diameter at the drawn eyeball scale
    geo = limbus_diameter_mm(a, [s.iris_size for s in subs], [s.eye_scale for s in subs])
    np.testing.assert_allclose(geo, d, atol=0.01)
    np.testing.assert_allclose([s.eye_scale for s in subs], r / a.eyeball_radius)
    # the linear option and the synthetic domain keep the model's eyeball
    lin = draw_subjects(5, seed=3, domain="real_like", assets=a, person_effects="linear")
    assert all(s.eye_scale == 1.0 for s in lin)
