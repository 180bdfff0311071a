"""The worker pool that renders a planned eye set (:func:`nodgaze.synth.eyeimages.sampling.plan_samples`).

Chunks of ``CHUNK`` samples are rendered by a process pool (workers forked from a forkserver), each
worker holding one :class:`~nodgaze.synth.eyeimages.render.EyeRenderer` built from the parent's assets (sent
once per worker: unpickling them is ~10x faster than decoding the textures again); a chunk is one render
batch, so the pixels never depend on the worker count. Per-sample effect seeds come from the plan. The
forkserver imports this module and loads the compiled kernels once (:func:`_server_preload`), so every
worker starts with numba and the kernels ready.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_LIMBUS, NUM_MARGIN
from nodgaze.synth.eyeimages.assets import load_assets
from nodgaze.synth.eyeimages.effects import apply_effects
from nodgaze.synth.eyeimages.render import EyeParams, EyeRenderer
from nodgaze.synth.eyeimages.sampling import eye_params_fields

__all__ = ["CHUNK", "RENDER_BATCH", "NUM_LM", "render_plan"]

CHUNK = 128
# samples per render_batch call, per backend: the compiled one renders a chunk at once; the open3d one
# keeps its previous 32 (its batch shares one ray-casting scene, meshes 1 m apart in float32, so larger
# batches would cost precision far from the origin)
RENDER_BATCH = {"compiled": 128, "open3d": 32}
PRELOAD_MODULE = "nodgaze.synth.eyeimages.server"
NUM_LM = NUM_MARGIN + NUM_CARUNCLE + NUM_LIMBUS


_WORKER: dict = {}


def _worker_init(shared_dir, height, width, supersample, eye_width_frac, antialias, backend="compiled", pool=False,
                 assets=None):
    if pool:
        # One process per core: library thread pools would only oversubscribe the cores.
        cv2.setNumThreads(1)
        threadpool_limits(1)
    _WORKER["renderer"] = EyeRenderer(shared_dir, height, width, supersample, eye_width_frac, antialias=antialias,
                                      backend=backend, assets=assets)


def _render_chunk(job):
    c0 = time.process_time()
    params, seeds, groups_box, color, effects, images = job
    r: EyeRenderer = _WORKER["renderer"]
    n = len(params)
    h, w = r.height, r.width
    out_img = np.zeros((n, h, w, 3) if color else (n, h, w), np.uint8) if images else None
    lm = np.zeros((n, NUM_LM, 2), np.float32)
    iris = np.zeros((n, 2), np.float32)
    lm3 = np.zeros((n, NUM_LM, 3), np.float32)
    iris3 = np.zeros((n, 3), np.float32)
    full = np.zeros((n, NUM_LM, 2), np.float32)

    geoms, boxes = r.geometries(params), []
    for i, (p, g) in enumerate(zip(params, geoms)):
        box = groups_box[i] if groups_box is not None else r.crop_box(g.full_landmarks_2d, p.crop_jitter)
        scale = np.array([w / box[2], h / box[3]])
        lm[i] = (g.full_landmarks_2d - box[:2]) * scale
        iris[i] = (g.full_iris_center_2d - box[:2]) * scale
        lm3[i] = g.landmarks_3d
        iris3[i] = g.landmarks_3d[NUM_MARGIN + NUM_CARUNCLE:].mean(axis=0)
        full[i] = g.full_landmarks_2d
        boxes.append(box)
    if images:
        # Batches of a fixed size inside a fixed-size chunk: the pixels never depend on the worker count.
        batch = RENDER_BATCH[r.backend]
        for s in range(0, n, batch):
            sl = slice(s, s + batch)
            for j, img in enumerate(r.render_batch(params[sl], geoms[sl], boxes[sl]), start=s):
                if not color:
                    img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
                out_img[j] = apply_effects(img, effects, np.random.default_rng(int(seeds[j])))
    return out_img, lm, iris, lm3, iris3, full, time.process_time() - c0


def _group_boxes(plan, renderer, groups):
    """One crop per group, from the landmarks at the group's neutral gaze (aligned pairs, §6.4.1)."""
    boxes = np.zeros((len(plan["params"]), 4))
    k = int(groups)
    for start in range(0, len(boxes), k):
        p = plan["params"][start]
        neutral = EyeParams(**{**eye_params_fields(p), "eye_pitchyaw": np.zeros(2)})
        g = renderer.geometry(neutral)
        boxes[start:start + k] = renderer.crop_box(g.full_landmarks_2d, p.crop_jitter)
    return boxes


def render_plan(plan: dict, init: tuple, groups, color: bool, effects: dict, images: bool,
                num_workers: int | None) -> list[tuple]:
    """Render every sample of ``plan``; ``init`` = the renderer's ``(shared_dir, height, width,
    supersample, eye_width_frac, antialias, backend)``. Returns per chunk ``(images, landmarks55, iris, landmarks3d,
    iris3d, full_landmarks55, cpu_seconds)`` (the CPU time the chunk took in its worker)."""
    n_total = len(plan["params"])
    boxes = None
    if groups:
        _worker_init(*init)
        boxes = _group_boxes(plan, _WORKER["renderer"], groups)
    jobs = []
    for s in range(0, n_total, CHUNK):
        sl = slice(s, s + CHUNK)
        jobs.append((plan["params"][sl], plan["effect_seeds"][sl], None if boxes is None else boxes[sl],
                     bool(color), effects, bool(images)))

    workers = int(num_workers) if num_workers else (os.cpu_count() or 1)
    workers = max(1, min(workers, len(jobs)))
    if mp.current_process().daemon:
        workers = 1  # a daemonic process (e.g. a DataLoader worker) may not start a pool
    if workers == 1:
        _worker_init(*init)
        return [_render_chunk(j) for j in jobs]
    # forkserver, not fork: a process that has already run OpenCV, OpenMP (torch) or BLAS thread pools
    # (a training job, the test suite) leaves their locks held in a forked child, which then hangs
    # (cv2.setNumThreads in the child deadlocked in pthread_cond_destroy). The server process imports the
    # renderer and loads the compiled kernels once (Open3D too for the open3d backend), with no thread
    # pools running, and every worker is forked from it.
    ctx = mp.get_context("forkserver")
    # (landmark-only sets need no pixels: then the server only imports the pool; the forkserver starts
    # once per process, so a later set with pixels has its workers load the kernels themselves)
    preload = ([PRELOAD_MODULE] if init[6] == "compiled" else [__name__, "open3d"]) if images else [__name__]
    # a job of Hydra's joblib launcher runs in a loky worker, whose start method is loky's: each worker of this
    # pool re-sets its parent's start method, so the server must know loky's contexts (else every worker dies
    # with "cannot find context for 'loky'" and the pool hangs up)
    if str(mp.get_start_method(allow_none=True) or "").startswith("loky"):
        preload.append("joblib.externals.loky.backend.context")
    ctx.set_forkserver_preload(preload)
    with ctx.Pool(workers, initializer=_worker_init, initargs=init + (True, load_assets(init[0]))) as pool:
        return pool.map(_render_chunk, jobs, chunksize=1)
