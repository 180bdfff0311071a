"""Compiled (numba) per-pixel kernels of the eye renderer: skin rasterisation, eyeball intersection and
shading, lid shadows (thesis §5.3; the model is described in :mod:`nodgaze.synth.eyeimages.render` and
docs/eyes.md, "What the renderer does").

Hand-written because no library does this job at this size: a 36x60 crop holds ~2,000 pixels, so the
per-call overhead of a general ray caster or of numpy temporaries dominates (docs/eyes.md, "Speed").

- :func:`raster_skin` finds, for every point of a regular grid in the output window, the nearest skin
  triangle along the camera ray through it: the projected triangle contains the point (edge functions),
  depth = the perspective-correct interpolation of ``1/z``, and the barycentrics are the ray-triangle
  hit's (``b_i = (l_i / z_i) * z``, ``l`` the screen-space barycentrics). This is exactly ray casting
  from the camera centre (the same hit, triangle and barycentrics), computed triangle by triangle.
- :func:`shade_rays` shades a list of window points: ray-sphere hits of the sclera and the corneal
  cap, the z-buffer test against the skin hit, Gouraud-lit textured skin, the refracted iris lookup,
  Lambert + Blinn-Phong, and lid shadows. A shadow ray along the (directional) light is a single point
  in the light's orthographic view, so the shadow test is a 2D point-in-triangle test there against
  the skin triangles binned in a small grid, with the hit distance from the interpolated depth along
  the light (exact, like a ray-triangle test: no shadow map resolution).
- Texture lookups are bilinear with replicated borders, texel centres at +0.5 (what ``cv2.remap``
  with ``INTER_LINEAR`` and ``BORDER_REPLICATE`` computes, without its 1/32-texel weight quantisation).

Compiled with ``cache=True``: the machine code is kept in ``__pycache__`` next to this file and loaded by
later processes (~0.5 s idle, 4.8 s measured at load average 15). ``scripts/install.sh`` compiles them
once (:func:`warm`; 84 s measured at load average 15 on the shared 2 cores, far less on a free core), so
the first render of a fresh install does not pay it; an edit of this file recompiles on the next call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["vertex_shading", "raster_skin", "shade_rays"]

SHADOW_GRID = 16
# LLVM fast-math without the no-NaN / no-inf assumptions (inf marks "no hit" here): reassociation,
# contraction to FMA, reciprocal and approximate-function rewrites (~10% faster, results change by rounding)
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(cache=True, fastmath=FASTMATH)
def _edge(ax, ay, bx, by, px, py):
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@njit(cache=True, fastmath=FASTMATH)
def vertex_shading(verts, tris, normal_sign, R_ca, t, box, cam, l_dir, ambient, light, focal, cx, cy, pad_frac,
                   keep, vdiff, vspec):
    """Per sample: ``keep (K, F)`` = triangles whose projected bounding box reaches into the window
    ``box`` widened by ``pad_frac`` of its width; Gouraud terms per vertex ``vdiff, vspec (K, V)``:
    ``ambient + light * max(n.l, 0)`` and ``0.06 * light * max(n.h, 0)**16`` with the vertex normal ``n``
    (sum of the incident faces' cross products, pointing out of the face: ``normal_sign``) and the
    Blinn-Phong half vector ``h`` of the view and light directions (thesis-free shading model, docs/eyes.md)."""
    k_n, n_v = verts.shape[0], verts.shape[1]
    n_f = tris.shape[0]
    nrm = np.empty((n_v, 3))
    su = np.empty(n_v)
    sv = np.empty(n_v)
    for k in range(k_n):
        for v in range(n_v):
            nrm[v, 0] = 0.0
            nrm[v, 1] = 0.0
            nrm[v, 2] = 0.0
            X = R_ca[k, 0, 0] * verts[k, v, 0] + R_ca[k, 0, 1] * verts[k, v, 1] + R_ca[k, 0, 2] * verts[k, v, 2] + t[k, 0]
            Y = R_ca[k, 1, 0] * verts[k, v, 0] + R_ca[k, 1, 1] * verts[k, v, 1] + R_ca[k, 1, 2] * verts[k, v, 2] + t[k, 1]
            Z = R_ca[k, 2, 0] * verts[k, v, 0] + R_ca[k, 2, 1] * verts[k, v, 1] + R_ca[k, 2, 2] * verts[k, v, 2] + t[k, 2]
            su[v] = X / Z * focal + cx
            sv[v] = Y / Z * focal + cy
        pad = pad_frac * box[k, 2]
        xlo, xhi = box[k, 0] - pad, box[k, 0] + box[k, 2] + pad
        ylo, yhi = box[k, 1] - pad, box[k, 1] + box[k, 3] + pad
        for f in range(n_f):
            i0, i1, i2 = tris[f, 0], tris[f, 1], tris[f, 2]
            keep[k, f] = (max(su[i0], su[i1], su[i2]) > xlo and min(su[i0], su[i1], su[i2]) < xhi
                          and max(sv[i0], sv[i1], sv[i2]) > ylo and min(sv[i0], sv[i1], sv[i2]) < yhi)
            ax = verts[k, i1, 0] - verts[k, i0, 0]
            ay = verts[k, i1, 1] - verts[k, i0, 1]
            az = verts[k, i1, 2] - verts[k, i0, 2]
            bx = verts[k, i2, 0] - verts[k, i0, 0]
            by = verts[k, i2, 1] - verts[k, i0, 1]
            bz = verts[k, i2, 2] - verts[k, i0, 2]
            nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            for i in (i0, i1, i2):
                nrm[i, 0] += nx
                nrm[i, 1] += ny
                nrm[i, 2] += nz
        lx, ly, lz = l_dir[k, 0], l_dir[k, 1], l_dir[k, 2]
        for v in range(n_v):
            nn = math.sqrt(nrm[v, 0] ** 2 + nrm[v, 1] ** 2 + nrm[v, 2] ** 2) + 1e-12
            nx, ny, nz = normal_sign * nrm[v, 0] / nn, normal_sign * nrm[v, 1] / nn, normal_sign * nrm[v, 2] / nn
            wx, wy, wz = cam[k, 0] - verts[k, v, 0], cam[k, 1] - verts[k, v, 1], cam[k, 2] - verts[k, v, 2]
            wn = math.sqrt(wx * wx + wy * wy + wz * wz)
            hx, hy, hz = wx / wn + lx, wy / wn + ly, wz / wn + lz
            hn = math.sqrt(hx * hx + hy * hy + hz * hz)
            vdiff[k, v] = ambient[k] + light[k] * max(nx * lx + ny * ly + nz * lz, 0.0)
            vspec[k, v] = 0.06 * light[k] * max((nx * hx + ny * hy + nz * hz) / hn, 0.0) ** 16


@njit(cache=True, fastmath=FASTMATH)
def raster_skin(verts, R_ca, t, box, keep, need, tris, focal, cx, cy, out_h, out_w, s, tri_out, bary_out, z_out):
    """Nearest skin hit per grid point of every sample's window (module docstring); only grid points in
    output pixels with ``need (K, out_h, out_w)`` are computed (the others keep tri -1).

    verts ``(K, V, 3)`` asset frame; ``R_ca (K, 3, 3)``, ``t (K, 3)``: asset -> camera; ``box (K, 4)`` the
    full-image window ``(x0, y0, w, h)``; ``keep (K, F)`` triangles to consider; grid points at
    ``((j + 0.5) / s, (i + 0.5) / s)`` output pixels, ``i < out_h * s``, ``j < out_w * s``. Writes
    ``tri_out (K, gh, gw)`` int32 (-1 = no skin), ``bary_out (K, gh, gw, 2)`` (``b1, b2`` of the hit
    ``(1 - b1 - b2) v0 + b1 v1 + b2 v2``) and ``z_out (K, gh, gw)`` camera depth (inf = none).
    """
    k_n, n_v = verts.shape[0], verts.shape[1]
    gh, gw = out_h * s, out_w * s
    sx = np.empty(n_v)
    sy = np.empty(n_v)
    iz = np.empty(n_v)
    sat = np.zeros((out_h + 1, out_w + 1), np.int64)  # summed-area table of ``need``
    for k in range(k_n):
        for i in range(out_h):
            for j in range(out_w):
                sat[i + 1, j + 1] = sat[i, j + 1] + sat[i + 1, j] - sat[i, j] + (1 if need[k, i, j] else 0)
        ax = out_w / box[k, 2]
        ay = out_h / box[k, 3]
        for v in range(n_v):
            X = R_ca[k, 0, 0] * verts[k, v, 0] + R_ca[k, 0, 1] * verts[k, v, 1] + R_ca[k, 0, 2] * verts[k, v, 2] + t[k, 0]
            Y = R_ca[k, 1, 0] * verts[k, v, 0] + R_ca[k, 1, 1] * verts[k, v, 1] + R_ca[k, 1, 2] * verts[k, v, 2] + t[k, 1]
            Z = R_ca[k, 2, 0] * verts[k, v, 0] + R_ca[k, 2, 1] * verts[k, v, 1] + R_ca[k, 2, 2] * verts[k, v, 2] + t[k, 2]
            iz[v] = 1.0 / Z if Z > 1e-6 else -1.0
            sx[v] = (focal * X / Z + cx - box[k, 0]) * ax
            sy[v] = (focal * Y / Z + cy - box[k, 1]) * ay
        for i in range(gh):
            for j in range(gw):
                tri_out[k, i, j] = -1
                z_out[k, i, j] = np.inf
        for f in range(tris.shape[0]):
            if not keep[k, f]:
                continue
            i0, i1, i2 = tris[f, 0], tris[f, 1], tris[f, 2]
            if iz[i0] <= 0 or iz[i1] <= 0 or iz[i2] <= 0:
                continue
            x0, y0, x1, y1, x2, y2 = sx[i0], sy[i0], sx[i1], sy[i1], sx[i2], sy[i2]
            area = _edge(x0, y0, x1, y1, x2, y2)
            if area == 0.0:
                continue
            jmin = max(0, int(math.ceil(min(x0, x1, x2) * s - 0.5)))
            jmax = min(gw - 1, int(math.floor(max(x0, x1, x2) * s - 0.5)))
            imin = max(0, int(math.ceil(min(y0, y1, y2) * s - 0.5)))
            imax = min(gh - 1, int(math.floor(max(y0, y1, y2) * s - 0.5)))
            if jmin > jmax or imin > imax:
                continue
            # no needed output pixel under the bounding box: nothing to do
            pi0, pi1, pj0, pj1 = imin // s, imax // s + 1, jmin // s, jmax // s + 1
            if sat[pi1, pj1] - sat[pi0, pj1] - sat[pi1, pj0] + sat[pi0, pj0] == 0:
                continue
            inv = 1.0 / area
            for i in range(imin, imax + 1):
                py = (i + 0.5) / s
                for j in range(jmin, jmax + 1):
                    if not need[k, i // s, j // s]:
                        continue
                    px = (j + 0.5) / s
                    l0 = _edge(x1, y1, x2, y2, px, py) * inv
                    l1 = _edge(x2, y2, x0, y0, px, py) * inv
                    l2 = 1.0 - l0 - l1
                    if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                        continue
                    z = 1.0 / (l0 * iz[i0] + l1 * iz[i1] + l2 * iz[i2])
                    if z < z_out[k, i, j]:
                        z_out[k, i, j] = z
                        tri_out[k, i, j] = f
                        bary_out[k, i, j, 0] = l1 * iz[i1] * z
                        bary_out[k, i, j, 1] = l2 * iz[i2] * z


@njit(cache=True, fastmath=FASTMATH)
def _bilinear(tex, i, layer, mx, my, out):
    """``out[:] = tex[i, layer]`` (``tex (N, L, T, T, 3)``) at remap coordinates (texel centres at integers),
    bilinear, replicated borders; indexed in place (no per-call array view)."""
    n = tex.shape[2]
    m = tex.shape[3]
    fx = math.floor(mx)
    fy = math.floor(my)
    ax = mx - fx
    ay = my - fy
    x0 = min(max(int(fx), 0), m - 1)
    x1 = min(max(int(fx) + 1, 0), m - 1)
    y0 = min(max(int(fy), 0), n - 1)
    y1 = min(max(int(fy) + 1, 0), n - 1)
    for c in range(3):
        top = tex[i, layer, y0, x0, c] * (1.0 - ax) + tex[i, layer, y0, x1, c] * ax
        bot = tex[i, layer, y1, x0, c] * (1.0 - ax) + tex[i, layer, y1, x1, c] * ax
        out[c] = top * (1.0 - ay) + bot * ay


@njit(cache=True, fastmath=FASTMATH)
def _interp(x, xp, fp):
    """``np.interp`` for one value (clamped at the ends)."""
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    w = (x - xp[lo]) / (xp[hi] - xp[lo])
    return fp[lo] + w * (fp[hi] - fp[lo])


@njit(cache=True, fastmath=FASTMATH)
def _sphere_hit(ox, oy, oz, dx, dy, dz, cy_, r):
    """First hit distance of a unit ray with the sphere of centre ``(0, cy_, 0)``, radius ``r``; inf if none."""
    px, py, pz = ox, oy - cy_, oz
    b = px * dx + py * dy + pz * dz
    disc = b * b - (px * px + py * py + pz * pz - r * r)
    if disc <= 0.0:
        return np.inf
    tt = -b - math.sqrt(disc)
    return tt if tt > 0.0 else np.inf


@njit(cache=True, fastmath=FASTMATH)
def _light_basis(lx, ly, lz):
    """Two unit vectors completing the light direction to an orthonormal basis."""
    if abs(lx) < 0.9:
        ax, ay, az = 1.0, 0.0, 0.0
    else:
        ax, ay, az = 0.0, 1.0, 0.0
    # e1 = normalize(l x a), e2 = l x e1
    e1x, e1y, e1z = ly * az - lz * ay, lz * ax - lx * az, lx * ay - ly * ax
    nn = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
    e1x, e1y, e1z = e1x / nn, e1y / nn, e1z / nn
    e2x, e2y, e2z = ly * e1z - lz * e1y, lz * e1x - lx * e1z, lx * e1y - ly * e1x
    return e1x, e1y, e1z, e2x, e2y, e2z


@njit(cache=True, fastmath=FASTMATH)
def _to_light_view(p, n, l):
    """Coordinates ``(a, b, c)`` of the first ``n`` points ``p`` in the light's orthonormal frame (c along ``l``)."""
    e1x, e1y, e1z, e2x, e2y, e2z = _light_basis(l[0], l[1], l[2])
    a = np.empty(n)
    b = np.empty(n)
    c = np.empty(n)
    for i in range(n):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        a[i] = x * e1x + y * e1y + z * e1z
        b[i] = x * e2x + y * e2y + z * e2z
        c[i] = x * l[0] + y * l[1] + z * l[2]
    return a, b, c


@njit(cache=True, fastmath=FASTMATH)
def _shadows(verts_k, tris, keep_k, l, qpos, qidx, n_q, tfar, occluded):
    """``occluded[qidx[i]] = True`` where the ray ``qpos[i] + s * l``, ``0 < s < tfar``, hits a kept
    skin triangle (module docstring: the test in the light's orthographic view)."""
    if n_q == 0:
        return
    qa, qb, qc = _to_light_view(qpos, n_q, l)
    amin, amax = qa.min(), qa.max()
    bmin, bmax = qb.min(), qb.max()
    cmin, cmax = qc.min(), qc.max() + tfar
    G = SHADOW_GRID
    da = (amax - amin) / G + 1e-9
    db = (bmax - bmin) / G + 1e-9
    va, vb, vc = _to_light_view(verts_k, verts_k.shape[0], l)
    n_f = tris.shape[0]
    counts = np.zeros(G * G + 1, np.int64)
    cell_lo = np.empty((n_f, 4), np.int64)
    use = np.zeros(n_f, np.bool_)
    for f in range(n_f):
        if not keep_k[f]:
            continue
        i0, i1, i2 = tris[f, 0], tris[f, 1], tris[f, 2]
        if max(vc[i0], vc[i1], vc[i2]) <= cmin or min(vc[i0], vc[i1], vc[i2]) >= cmax:
            continue
        a0, a1 = min(va[i0], va[i1], va[i2]), max(va[i0], va[i1], va[i2])
        b0, b1 = min(vb[i0], vb[i1], vb[i2]), max(vb[i0], vb[i1], vb[i2])
        if a1 < amin or a0 > amax or b1 < bmin or b0 > bmax:
            continue
        ja0 = min(max(int((a0 - amin) / da), 0), G - 1)
        ja1 = min(max(int((a1 - amin) / da), 0), G - 1)
        jb0 = min(max(int((b0 - bmin) / db), 0), G - 1)
        jb1 = min(max(int((b1 - bmin) / db), 0), G - 1)
        cell_lo[f, 0], cell_lo[f, 1], cell_lo[f, 2], cell_lo[f, 3] = ja0, ja1, jb0, jb1
        use[f] = True
        for ia in range(ja0, ja1 + 1):
            for ib in range(jb0, jb1 + 1):
                counts[ia * G + ib + 1] += 1
    for c in range(G * G):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    cells = np.empty(counts[G * G], np.int64)
    for f in range(n_f):
        if not use[f]:
            continue
        for ia in range(cell_lo[f, 0], cell_lo[f, 1] + 1):
            for ib in range(cell_lo[f, 2], cell_lo[f, 3] + 1):
                c = ia * G + ib
                cells[fill[c]] = f
                fill[c] += 1
    for i in range(n_q):
        ia = min(max(int((qa[i] - amin) / da), 0), G - 1)
        ib = min(max(int((qb[i] - bmin) / db), 0), G - 1)
        c = ia * G + ib
        for p in range(counts[c], counts[c + 1]):
            f = cells[p]
            i0, i1, i2 = tris[f, 0], tris[f, 1], tris[f, 2]
            area = _edge(va[i0], vb[i0], va[i1], vb[i1], va[i2], vb[i2])
            if area == 0.0:
                continue
            l0 = _edge(va[i1], vb[i1], va[i2], vb[i2], qa[i], qb[i]) / area
            l1 = _edge(va[i2], vb[i2], va[i0], vb[i0], qa[i], qb[i]) / area
            l2 = 1.0 - l0 - l1
            if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                continue
            sd = l0 * vc[i0] + l1 * vc[i1] + l2 * vc[i2] - qc[i]
            if sd > 0.0 and sd < tfar:
                occluded[qidx[i]] = True
                break


@njit(cache=True, fastmath=FASTMATH)
def _iris_remap(rho, iris_size, pupil_size, rho_limbus, pupil_in_texture):
    """Scalar version of ``EyeRenderer._iris_remap`` with zones (0 sclera, 1 iris, 2 pupil)."""
    r_iris = rho_limbus * iris_size
    q = rho / r_iris
    p0 = pupil_in_texture
    p = min(max(pupil_size, 0.05), 0.9)
    if q < 1.0:
        if q < p:
            return q * (p0 / p) * rho_limbus, 2
        return (p0 + (q - p) * (1 - p0) / (1 - p)) * rho_limbus, 1
    rho_out = 0.36
    return rho_limbus + (rho - r_iris) * (rho_out - rho_limbus) / (rho_out - r_iris), 0


@njit(cache=True, fastmath=FASTMATH)
def shade_rays(flat, s, tri_g, bary_g, z_g, box, R_ca, cam, R_eye, verts, keep, tris, vdiff, vspec, face_tex,
               skin_tex, skin_idx, iris_tex, iris_idx, l_dir, ambient, light, iris_size, pupil, lash, w_down,
               gain, background, uv_theta, uv_rho, consts, rgb_out, cls_out):
    """Colour ``rgb_out (N, 3)`` float32, clipped to [0, 1], and surface class ``cls_out (N,)`` of the camera
    rays through the points ``flat`` (grouped by sample) of the ``s`` grid of :func:`raster_skin`:
    ``flat = (k * out_h * s + i) * out_w * s + j`` is the point ``((j + 0.5) / s, (i + 0.5) / s)`` (output
    pixels) of sample ``k``, whose skin hit is ``tri_g, bary_g, z_g`` (flattened raster outputs). Classes:
    0 none, 1 skin, 2-4 sclera / iris / pupil seen directly, 5-7 the same through the cornea, 9 specular glint.

    ``consts`` = (focal, cx, cy, out_h, out_w, eyeball_radius, cornea_center, cornea_radius, iris_plane,
    rho_limbus, pupil_in_texture, cornea_eta, shadow_range, shadow_strength).
    """
    focal, cx, cy, out_h, out_w = consts[0], consts[1], consts[2], consts[3], consts[4]
    r_e, c_cor, r_c, iris_plane, rho_limbus = consts[5], consts[6], consts[7], consts[8], consts[9]
    p0_tex, eta, tfar, s_strength = consts[10], consts[11], consts[12], consts[13]
    n = flat.shape[0]
    gw = int(out_w) * s
    n_pix = int(out_h) * s * gw
    ks = flat // n_pix
    T = iris_tex.shape[2]
    alb = np.empty(3)
    alb2 = np.empty(3)
    # per ray of one sample (index r - start), kept between the passes: eyeball albedo, Lambert term,
    # specular base, class, shadow-ray origin
    longest, run = 0, 0
    for r in range(n):
        run = run + 1 if r > 0 and ks[r] == ks[r - 1] else 1
        longest = max(longest, run)
    e_alb = np.empty((longest, 3))
    e_ndl = np.empty(longest)
    e_spec = np.empty(longest)
    e_cls = np.empty(longest, np.uint8)
    qpos = np.empty((longest, 3))
    qidx = np.empty(longest, np.int64)
    occluded = np.empty(longest, np.bool_)
    start = 0
    while start < n:
        k = ks[start]
        stop = start
        while stop < n and ks[stop] == k:
            stop += 1
        occluded[:stop - start] = False
        bx0, by0, bw, bh = box[k, 0], box[k, 1], box[k, 2], box[k, 3]
        lx, ly, lz = l_dir[k, 0], l_dir[k, 1], l_dir[k, 2]
        ox, oy, oz = cam[k, 0], cam[k, 1], cam[k, 2]
        # camera centre in the eyeball frame (R_eye^T o)
        olx = R_eye[k, 0, 0] * ox + R_eye[k, 1, 0] * oy + R_eye[k, 2, 0] * oz
        oly = R_eye[k, 0, 1] * ox + R_eye[k, 1, 1] * oy + R_eye[k, 2, 1] * oz
        olz = R_eye[k, 0, 2] * ox + R_eye[k, 1, 2] * oy + R_eye[k, 2, 2] * oz
        n_q = 0
        for r in range(start, stop):
            g = flat[r]
            pix = g - k * n_pix
            xr = (pix % gw + 0.5) / s
            yr = (pix // gw + 0.5) / s
            dcx = (bx0 + xr * (bw / out_w) - cx) / focal
            dcy = (by0 + yr * (bh / out_h) - cy) / focal
            norm = math.sqrt(dcx * dcx + dcy * dcy + 1.0)
            # ray direction in the asset frame: R_ca^T d_cam
            ex, ey, ez = dcx / norm, dcy / norm, 1.0 / norm
            dx = R_ca[k, 0, 0] * ex + R_ca[k, 1, 0] * ey + R_ca[k, 2, 0] * ez
            dy = R_ca[k, 0, 1] * ex + R_ca[k, 1, 1] * ey + R_ca[k, 2, 1] * ez
            dz = R_ca[k, 0, 2] * ex + R_ca[k, 1, 2] * ey + R_ca[k, 2, 2] * ez
            f = tri_g[g]
            t_skin = z_g[g] * norm if f >= 0 else np.inf
            dlx = R_eye[k, 0, 0] * dx + R_eye[k, 1, 0] * dy + R_eye[k, 2, 0] * dz
            dly = R_eye[k, 0, 1] * dx + R_eye[k, 1, 1] * dy + R_eye[k, 2, 1] * dz
            dlz = R_eye[k, 0, 2] * dx + R_eye[k, 1, 2] * dy + R_eye[k, 2, 2] * dz
            t_eye = _sphere_hit(olx, oly, olz, dlx, dly, dlz, 0.0, r_e)
            t_cor = _sphere_hit(olx, oly, olz, dlx, dly, dlz, -c_cor, r_c)
            t_ball = min(t_eye, t_cor)
            if t_ball < t_skin:
                cornea = t_cor <= t_eye
                plx, ply, plz = olx + dlx * t_ball, oly + dly * t_ball, olz + dlz * t_ball
                if cornea:
                    nlx, nly, nlz = plx / r_c, (ply + c_cor) / r_c, plz / r_c
                else:
                    nlx, nly, nlz = plx / r_e, ply / r_e, plz / r_e
                if cornea:
                    # refracted (Snell) to the limbus plane: the iris is seen on its own plane
                    c1 = -(nlx * dlx + nly * dly + nlz * dlz)
                    k2 = max(1.0 - eta * eta * (1.0 - c1 * c1), 0.0)
                    f2 = eta * c1 - math.sqrt(k2)
                    tx, ty, tz = eta * dlx + f2 * nlx, eta * dly + f2 * nly, eta * dlz + f2 * nlz
                    s_plane = (-iris_plane - ply) / max(ty, 1e-6)
                    qx, qz = plx + s_plane * tx, plz + s_plane * tz
                    rq = math.hypot(qx, qz)
                    theta = math.atan2(rq, iris_plane)
                else:
                    qx, qz = plx, plz
                    rq = math.hypot(qx, qz)
                    rr = math.sqrt(plx * plx + ply * ply + plz * plz)
                    theta = math.acos(min(max(-ply / rr, -1.0), 1.0))
                # azimuth about the optical axis: (cos, sin) of atan2(qz, qx)
                ca, sa = (qx / rq, qz / rq) if rq > 0.0 else (1.0, 0.0)
                rho = _interp(theta, uv_theta, uv_rho)
                rho_tex, zone = _iris_remap(rho, iris_size[k], pupil[k], rho_limbus, p0_tex)
                _bilinear(iris_tex, iris_idx[k], 0, (0.5 + rho_tex * ca) * T - 0.5,
                          (1.0 - (0.5 + rho_tex * sa)) * T - 0.5, alb)
                nax = R_eye[k, 0, 0] * nlx + R_eye[k, 0, 1] * nly + R_eye[k, 0, 2] * nlz
                nay = R_eye[k, 1, 0] * nlx + R_eye[k, 1, 1] * nly + R_eye[k, 1, 2] * nlz
                naz = R_eye[k, 2, 0] * nlx + R_eye[k, 2, 1] * nly + R_eye[k, 2, 2] * nlz
                ndl = max(nax * lx + nay * ly + naz * lz, 0.0)
                hx, hy, hz = lx - dx, ly - dy, lz - dz
                hn = math.sqrt(hx * hx + hy * hy + hz * hz)
                nh = max((nax * hx + nay * hy + naz * hz) / hn, 0.0)
                sp = (1.2 * nh ** 150 if cornea else 0.12 * nh ** 40) * light[k]
                q = r - start
                e_alb[q, 0], e_alb[q, 1], e_alb[q, 2] = alb[0], alb[1], alb[2]
                e_ndl[q] = ndl
                e_spec[q] = sp
                e_cls[q] = 2 + zone + (3 if cornea else 0)
                cls_out[r] = 2
                if ndl > 0.0:
                    qpos[n_q, 0] = ox + dx * t_ball + nax * 0.05
                    qpos[n_q, 1] = oy + dy * t_ball + nay * 0.05
                    qpos[n_q, 2] = oz + dz * t_ball + naz * 0.05
                    qidx[n_q] = q
                    n_q += 1
            elif f >= 0:
                b1, b2 = bary_g[g, 0], bary_g[g, 1]
                b0 = 1.0 - b1 - b2
                i0, i1, i2 = tris[f, 0], tris[f, 1], tris[f, 2]
                diff = b0 * vdiff[k, i0] + b1 * vdiff[k, i1] + b2 * vdiff[k, i2]
                spec = b0 * vspec[k, i0] + b1 * vspec[k, i1] + b2 * vspec[k, i2]
                mx = b0 * face_tex[f, 0, 0] + b1 * face_tex[f, 1, 0] + b2 * face_tex[f, 2, 0]
                my = b0 * face_tex[f, 0, 1] + b1 * face_tex[f, 1, 1] + b2 * face_tex[f, 2, 1]
                lv = b0 * face_tex[f, 0, 2] + b1 * face_tex[f, 1, 2] + b2 * face_tex[f, 2, 2]
                s_i = skin_idx[k]
                _bilinear(skin_tex, s_i, 0, mx, my, alb)
                wd = w_down[k]
                if wd > 0.0:
                    _bilinear(skin_tex, s_i, 1, mx, my, alb2)
                    for c in range(3):
                        alb[c] = alb[c] * (1.0 - wd) + alb2[c] * wd
                dark = 1.0 - lash[k] * lv
                for c in range(3):
                    rgb_out[r, c] = min(max(alb[c] * dark * gain[k, c] * diff + spec, 0.0), 1.0)
                cls_out[r] = 1
            else:
                for c in range(3):
                    rgb_out[r, c] = min(max(background[k, c], 0.0), 1.0)
                cls_out[r] = 0
        # lid shadows on the lit eyeball rays of this sample
        _shadows(verts[k], tris, keep[k], l_dir[k], qpos, qidx, n_q, tfar, occluded)
        amb = 0.8 * ambient[k]
        li = light[k]
        for r in range(start, stop):
            if cls_out[r] != 2:
                continue
            q = r - start
            vis = 0.0
            if e_ndl[q] > 0.0:
                vis = 1.0 - s_strength if occluded[q] else 1.0
            sp = e_spec[q] * vis
            shade = amb + li * e_ndl[q] * vis
            for c in range(3):
                rgb_out[r, c] = min(max(e_alb[q, c] * shade + sp, 0.0), 1.0)
            cls_out[r] = 9 if sp > 0.05 else e_cls[q]
        start = stop


def warm() -> None:
    """Call every kernel once on a one-triangle scene with the argument types the renderer uses, so that
    the compiled code is loaded (from the cache, or compiled) in this process: the render pool's
    forkserver calls it once and every worker forked from it starts with the kernels ready."""
    i8 = np.int64
    verts = np.array([[[-1.0, -1.0, 20.0], [1.0, -1.0, 20.0], [0.0, 1.0, 20.0]]])
    R = np.eye(3)[None].copy()
    t = np.array([[0.0, 0.0, 100.0]])
    box = np.array([[300.0, 220.0, 40.0, 24.0]])
    tris = np.array([[0, 1, 2]], i8)
    keep = np.ones((1, 1), np.bool_)
    vdiff, vspec = np.zeros((1, 3)), np.zeros((1, 3))
    cam = np.array([[0.0, 0.0, -100.0]])
    l_dir = np.array([[0.0, -1.0, 0.0]])
    one = np.ones(1)
    vertex_shading(verts, tris, 1.0, R, t, box, cam, l_dir, one, one, 500.0, 320.0, 240.0, 0.05, keep, vdiff, vspec)
    h, w = 2, 3
    tri = np.empty((1, h, w), np.int32)
    bary = np.empty((1, h, w, 2))
    z = np.empty((1, h, w))
    raster_skin(verts, R, t, box, keep, np.ones((1, h, w), np.bool_), tris, 500.0, 320.0, 240.0, h, w, 1, tri, bary,
                z)
    n = h * w
    consts = np.array([500.0, 320.0, 240.0, h, w, 12.0, 4.3, 8.7, 9.0, 0.2, 0.47, 0.73, 4.0, 0.6])
    rgb = np.empty((n, 3), np.float32)
    cls = np.empty(n, np.uint8)
    tex5 = np.zeros((1, 2, 4, 4, 3), np.float32)
    tex4 = np.zeros((1, 1, 4, 4, 3), np.float32)
    theta = np.linspace(0.0, 1.5, 8)
    shade_rays(np.arange(n, dtype=i8), 1, tri.reshape(-1), bary.reshape(-1, 2), z.reshape(-1), box, R, cam, R, verts, keep, tris,
               vdiff, vspec, np.zeros((1, 3, 3)), tex5, np.zeros(1, i8), tex4, np.zeros(1, i8), l_dir, one, one, one,
               one, one, np.zeros(1), one.reshape(1, 1) * np.ones((1, 3)), np.ones((1, 3)), theta, theta * 0.3, consts,
               rgb, cls)
