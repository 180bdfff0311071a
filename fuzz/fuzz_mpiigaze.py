"""atheris target: MPIIGaze dayYY.mat and evaluation lists (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["mpiigaze_mat", "mpiigaze"])
