"""atheris target: UnityEyes JSON, JSON + image pairs (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["unityeyes_json", "unityeyes"])
