"""Scores chutelab piv results against a synthetic run's truth.h5 (docs/formats.md) over the
seeded windows (piv/count > 0): RMS error of every vector with a value, valid vectors off by
more than 0.5 and 0.2 px, replaced vectors, and the RMS of the interior and of the grid's border
ring. Reads the files through h5dump (Debian hdf5-tools), so only numpy is needed.

    python3 bench/piv_rig_score.py TRUTH.h5 RESULT.h5 [RESULT.h5 ...]
"""
import os
import subprocess
import sys
import tempfile

import numpy as np

REPLACED = 1 << 6  # piv/include/chutelab/piv/status.hpp


def dataset(path, name, dtype):
    fd, out = tempfile.mkstemp()
    os.close(fd)
    try:
        subprocess.run(["h5dump", "-d", name, "-b", "LE", "-o", out, path], check=True,
                       stdout=subprocess.DEVNULL)
        return np.fromfile(out, dtype=dtype)
    finally:
        os.remove(out)


def main(truth_path, results):
    nx = dataset(truth_path, "/piv/grid_x", "<f8").size
    ny = dataset(truth_path, "/piv/grid_y", "<f8").size
    shape = (-1, ny, nx)
    tu = dataset(truth_path, "/piv/u", "<f8").reshape(shape)
    tv = dataset(truth_path, "/piv/v", "<f8").reshape(shape)
    seeded = dataset(truth_path, "/piv/count", "<i4").reshape(shape) > 0
    interior = np.zeros_like(seeded)
    interior[:, 1:-1, 1:-1] = True
    for path in results:
        u = dataset(path, "/pairs/u", "<f4").reshape(shape)
        v = dataset(path, "/pairs/v", "<f4").reshape(shape)
        status = dataset(path, "/pairs/status", "<u4").reshape(shape)
        has = np.isfinite(u) & seeded
        valid = (status == 0) & seeded
        off = np.hypot(u - tu, v - tv)
        square = ((u - tu) ** 2 + (v - tv) ** 2) / 2
        rms = lambda where: np.sqrt(square[where].mean())
        print(f"{os.path.basename(path)}: RMS {rms(has):.4f} px over {has.sum()} vectors, "
              f"valid off > 0.5 px {(off[valid] > 0.5).sum()}, > 0.2 px {(off[valid] > 0.2).sum()}, "
              f"replaced {((status & REPLACED) != 0)[seeded].sum()}, "
              f"interior {rms(has & interior):.4f} px, border ring {rms(has & ~interior):.4f} px")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
