"""Writers of tiny files in each dataset's exact format (used by the reader tests)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import cv2
import numpy as np

from nodgaze.geometry import FRONTAL_R, pitchyaw_to_vector, rotation_matrix_to_rodrigues, rot_y


def eye_image(seed: int, hw=(36, 60)) -> np.ndarray:
    """A deterministic, asymmetric eye-like image (dark disc left of centre) for flip checks."""
    rng = np.random.default_rng(seed)
    img = (rng.integers(100, 140, hw)).astype(np.uint8)
    cv2.circle(img, (hw[1] // 2 - 8, hw[0] // 2), 6, 30, -1)
    return img


def write_mpiigaze(root: Path, people=("p00", "p01"), days=("day01", "day02"), n=4, eval_lines=None,
                   with_filenames=True) -> dict:
    """Data/Normalized/pXX/dayYY.mat + evaluation lists. Returns the labels written, keyed by (p, day, eye, i)."""
    import scipy.io

    labels = {}
    for pi, p in enumerate(people):
        d = root / "Data" / "Normalized" / p
        d.mkdir(parents=True, exist_ok=True)
        lines = []
        for di, day in enumerate(days):
            data = {}
            for ei, eye in enumerate(("left", "right")):
                py = np.array([[0.05 * i - 0.1, 0.1 * i - 0.2 + 0.01 * ei] for i in range(n)])
                gaze = pitchyaw_to_vector(py)
                pose = np.array([[0.0, 0.05 * i, 0.0] for i in range(n)])  # head yaw 0.05 i (see test)
                imgs = np.stack([eye_image(100 * pi + 10 * di + i + 1000 * ei) for i in range(n)])
                data[eye] = {"gaze": gaze, "image": imgs, "pose": pose}
                for i in range(n):
                    labels[(p, day, eye, i)] = (py[i], imgs[i])
                    lines.append(f"{day}/{i + 1:04d}.jpg {eye}")
            mat = {"data": data}
            if with_filenames:
                mat["filenames"] = np.array([f"{i + 1:04d}.jpg" for i in range(n)], dtype=object).reshape(-1, 1)
            scipy.io.savemat(str(d / f"{day}.mat"), mat)
        ev = root / "Evaluation Subset" / "sample list for eye image"
        ev.mkdir(parents=True, exist_ok=True)
        (ev / f"{p}.txt").write_text("\n".join(eval_lines if eval_lines is not None else lines) + "\n")
    return labels


def write_utmultiview(root: Path, people=("s00", "s01", "s02"), folder="test", groups=2, rows=3,
                      hw=(36, 60)) -> None:
    for pi, p in enumerate(people):
        d = root / p / folder
        d.mkdir(parents=True, exist_ok=True)
        for g in range(groups):
            for eye in ("left", "right"):
                lines = []
                with zipfile.ZipFile(d / f"{g:03d}_{eye}.zip", "w") as zf:
                    for r in range(rows):
                        gz = pitchyaw_to_vector([0.1 * r, -0.2 + 0.1 * g])
                        rv = [0.0, 0.1 * r, 0.0]
                        tr = [10.0, 20.0, 600.0]
                        lines.append(",".join(f"{v:.6f}" for v in [*gz, *rv, *tr]))
                        ok, buf = cv2.imencode(".bmp", eye_image(pi * 100 + g * 10 + r, hw))
                        zf.writestr(f"{r:08d}.bmp", buf.tobytes())
                (d / f"{g:03d}_{eye}.csv").write_text("\n".join(lines) + "\n")


def write_eyediap_session(root: Path, name="1_A_CS_S", frames=6, size=(640, 480), eye_left_m=(0.03, 0.0, 0.6),
                          eye_right_m=(-0.03, 0.0, 0.6), target_m=None, R_head=None, cam_T_m=(0.0, 0.0, -0.1),
                          cam_R=None) -> Path:
    """A session with a frontal head, eyes 60 cm away; positions are given in the RGB camera frame (m).

    The calibration places the camera in the world, ``X_world = cam_R X_cam + cam_T_m`` (EYEDIAP's
    camera-to-world reading); T is non-zero so the camera centre is not the all-zero "unlabelled" marker.
    eye_tracking.txt carries the eyes' true 2D projections in its first 4 values.
    The left eye's projection is marked by a black disc in every frame; the target defaults to a point
    straight ahead of the left eye towards the camera (gaze (0, 0) after normalisation).
    """
    d = root / "Data" / name
    d.mkdir(parents=True, exist_ok=True)
    cR = np.eye(3) if cam_R is None else np.asarray(cam_R, dtype=np.float64)
    w, h = size
    f = 500.0
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
    (d / "rgb_vga_calibration.txt").write_text(
        f"[resolution]\n{w};{h}\n[intrinsics]\n" + "\n".join(";".join(f"{v:.6f}" for v in r) for r in K)
        + "\n[R]\n" + "\n".join(";".join(f"{v:.9f}" for v in r) for r in cR) + "\n[T]\n" + "\n".join(f"{v:.6f}" for v in cam_T_m) + "\n")
    R_head = FRONTAL_R if R_head is None else R_head
    R_head_world = cR @ R_head
    el, er = np.array(eye_left_m), np.array(eye_right_m)
    target = el * np.array([1, 1, 0]) if target_m is None else np.array(target_m)  # on the camera plane
    off = np.array(cam_T_m)
    elw, erw, tw = cR @ el + off, cR @ er + off, cR @ target + off
    proj = [(K @ (x * 1000.0))[:2] / (x[2] * 1000.0) for x in (el, er)]
    hp = ["frame;rot[0];rot[1];rot[2];rot[3];rot[4];rot[5];rot[6];rot[7];rot[8];trans[0];trans[1];trans[2]"]
    et = ["frame;left_x;left_y;right_x;right_y;ld_x;ld_y;rd_x;rd_y;lh_x;lh_y;rh_x;rh_y;l3x;l3y;l3z;r3x;r3y;r3z"]
    tg = ["frame;x;y;x3;y3;z3"]
    for fr in range(frames):
        hp.append(";".join([str(fr), *(f"{v:.9f}" for v in R_head_world.reshape(-1)), "0", "0", "0.6"]))
        zero = fr == 3  # an unlabelled frame
        e3 = [0.0] * 6 if zero else [*elw, *erw]
        e2 = ["0"] * 4 if zero else [f"{v:.4f}" for v in (*proj[0], *proj[1])]
        et.append(";".join([str(fr)] + e2 + ["0"] * 8 + [f"{v:.9f}" for v in e3]))
        tg.append(";".join([str(fr), "0", "0", *(f"{v:.9f}" for v in tw)]))
    (d / "head_pose.txt").write_text("\n".join(hp) + "\n")
    (d / "eye_tracking.txt").write_text("\n".join(et) + "\n")
    tname = "ball_tracking.txt" if "_FT_" in name else "screen_coordinates.txt"
    if tname == "ball_tracking.txt":
        tg = ["frame;x;y;dx;dy;hx;hy;x3;y3;z3"] + [";".join([ln.split(";")[0], "0", "0", "0", "0", *ln.split(";")[1:]])
                                                     for ln in tg[1:]]
    (d / tname).write_text("\n".join(tg) + "\n")
    u, v = (K @ (el * 1000.0))[:2] / (el[2] * 1000.0)
    vw = cv2.VideoWriter(str(d / "rgb_vga.mov"), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (w, h))
    for fr in range(frames):
        img = np.full((h, w, 3), 180, np.uint8)
        cv2.circle(img, (int(round(u)), int(round(v))), 4, (0, 0, 0), -1)
        vw.write(img)
    vw.release()
    return d


def write_gi4e(root: Path, names=("001_01.png", "002_01.png")) -> None:
    """images/xxx_yy.png (800x600, two eyes with dark irises) + labels/image_labels.txt."""
    (root / "images").mkdir(parents=True)
    (root / "labels").mkdir()
    lines = []
    for i, name in enumerate(names):
        img = np.full((600, 800), 200, np.uint8)
        # person's right eye on the image left: corners at x 280 / 320, iris at 305; left eye: 480/520, iris 495
        for c0, c1, ix in ((280, 320, 305), (480, 520, 495)):
            cv2.ellipse(img, ((c0 + c1) // 2, 300), (20, 8), 0, 0, 360, 150, -1)
            cv2.circle(img, (ix, 300), 5, 20 + i, -1)
        cv2.imwrite(str(root / "images" / name), img)
        pts = [280, 299.5, 305, 299.5, 320, 299.5, 520, 299.5, 495, 299.5, 480, 299.5]
        lines.append(name + "\t" + " ".join(f"{v:.1f}" for v in pts))
    (root / "labels" / "image_labels.txt").write_text("\n".join(lines) + "\n")


def write_columbia(root: Path, shared_dir: Path, name="0001_2m_15P_10V_-5H.jpg") -> None:
    """A ColumbiaGaze-named copy of the real BIWI fixture face (dlib finds it)."""
    (root / name[:4]).mkdir(parents=True, exist_ok=True)
    face = shared_dir / "fixtures" / "biwi" / "hpdb" / "01" / "frame_00003_rgb.png"
    cv2.imwrite(str(root / name[:4] / name), cv2.imread(str(face)))


def write_gi4e_faces(root: Path, shared_dir: Path, shift=(0.0, 0.0), blank: str | None = "002_01.png") -> dict:
    """GI4E layout with the real BIWI fixture face (dlib finds it) as ``001_01.png``, labelled at dlib's own
    eye corners moved by ``shift`` pixels, the iris centres between them; ``blank`` (a face-less grey image,
    dlib finds nothing) labelled like it. Returns ``{"lm68": dlib's 68 points, "labels": (6, 2) points}``
    in the reader's pixel-corner convention."""
    from nodgaze.data.columbiagaze import default_predictor_path, dlib_landmarks
    from nodgaze.data.common import read_image

    (root / "images").mkdir(parents=True)
    (root / "labels").mkdir()
    face = cv2.imread(str(shared_dir / "fixtures" / "biwi" / "hpdb" / "01" / "frame_00003_rgb.png"))
    cv2.imwrite(str(root / "images" / "001_01.png"), face)
    lm68 = dlib_landmarks(read_image(root / "images" / "001_01.png"), default_predictor_path())
    pts = []
    for a, b in ((36, 39), (42, 45)):  # the person's right eye (image left), then the left one
        c0, c1 = lm68[a] + shift, lm68[b] + shift
        pts += [c0, 0.5 * (c0 + c1), c1]
    pts = np.array(pts)
    line = " ".join(f"{v:.3f}" for v in (pts - 0.5).ravel())  # the file's pixel-centre convention
    lines = [f"001_01.png {line}"]
    if blank:
        cv2.imwrite(str(root / "images" / blank), np.full(face.shape[:2], 128, np.uint8))
        lines.append(f"{blank} {line}")
    (root / "labels" / "image_labels.txt").write_text("\n".join(lines) + "\n")
    return {"lm68": lm68, "labels": pts}
