"""What the example gear's scripts share: errors, HDF5 strings, Euler-parameter rotations
and outputs written beside and renamed when complete."""
import os
import sys
import tempfile

import h5py
import numpy as np


def fail(msg):
    print(f"{os.path.basename(sys.argv[0])}: error: {msg}", file=sys.stderr)
    sys.exit(1)


def strings(ds):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in ds[()]]


def open_h5(path):
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: not a readable HDF5 file ({e})")


def rotation_matrix(e):
    """The rotation of the Euler parameters e = (e0, e1, e2, e3)."""
    e0, e1, e2, e3 = e
    return np.array([[e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
                     [2 * (e1 * e2 + e0 * e3), e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3, 2 * (e2 * e3 - e0 * e1)],
                     [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3]])


def small_rotation(e, de):
    """The small rotation (global axes) that perturbs Euler parameters e by de:
    e + de = (1, dtheta/2) e, so dtheta = 2 (e0 dv - de0 v - dv x v) with e = (e0, v)."""
    return 2 * (e[0] * de[1:] - de[0] * e[1:] - np.cross(de[1:], e[1:]))


def new_file_mode():
    """The permissions a file created here gets: 0666 less the umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic(path, write):
    """Calls write(temporary path) beside `path`, then renames it onto `path`."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        fail(f"{path}: the output directory does not exist")
    fd, tmp = tempfile.mkstemp(dir=d, prefix="." + os.path.basename(path) + ".", suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        write(tmp)
        # mkstemp creates the file for its owner only; the result gets the permissions
        # any file written here would, like the stages' outputs.
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
