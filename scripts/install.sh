#!/usr/bin/env bash
# Installs everything nodgaze needs into ./.venv (idempotent): the Debian library Open3D loads
# (libusb-1.0-0), then the package with its test extras. Called by `make train` / `make test`.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then
  echo "[install] libusb-1.0-0 (needed by open3d) is missing; installing it with apt-get"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null
fi

# the realism test of redirected eyes is checked in a real headless browser: Debian's chromium and its
# driver (set NODGAZE_NO_BROWSER=1 to skip; that one test is then skipped)
if [ -z "${NODGAZE_NO_BROWSER:-}" ] && ! command -v chromedriver >/dev/null 2>&1; then
  echo "[install] chromium + chromium-driver (headless browser for the realism-test check) with apt-get"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
fi

# ffprobe (Debian ffmpeg) checks that the annotated MP4 of `python analyze.py` plays (the analysis itself
# writes it with OpenCV and needs no ffmpeg; NODGAZE_NO_FFMPEG=1 skips; the test then reads it with OpenCV)
if [ -z "${NODGAZE_NO_FFMPEG:-}" ] && ! command -v ffprobe >/dev/null 2>&1; then
  echo "[install] ffmpeg (ffprobe checks the analysis video) with apt-get"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq ffmpeg >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[install] creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
echo "[install] pip install -e .[test] (torch CPU build pinned in pyproject.toml)"
"$VENV/bin/python" -m pip install -q -e '.[test]' 2>&1 | grep -v -E "is ignored: it is neither a file nor a directory" || true
"$VENV/bin/python" -c "import nodgaze, torch, lightning, hydra, open3d, cv2, sklearn, dlib, eos" \
  || { echo "[install] import check failed"; exit 1; }
# compile the eye renderer's numba kernels once into their on-disk cache (src/nodgaze/synth/eyeimages/__pycache__),
# so that the first render of a fresh install does not pay the ~15-90 s compilation
"$VENV/bin/python" -c "from nodgaze.synth.eyeimages import kernels; kernels.warm()" \
  || { echo "[install] compiling the eye-renderer kernels failed"; exit 1; }
echo "[install] done"
