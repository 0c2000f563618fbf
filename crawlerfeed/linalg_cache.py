"""scipy.linalg's answers remembered across processes by content (crawlerfeed/memo.py's
ArrayStore), so that a command that sets up the same blocks again needs no scipy: importing
scipy.linalg is 0.25-0.7 s, twice `import numpy`, of a `crawlerfeed check` that computes
three small eigenproblems with it (the screw chain's modes), and a run adds the step
tables of the drive loops (expm of their augmented matrices).

    w2, V = eigh(K, M)     # scipy.linalg.eigh(K, M), bit for bit
    E = expm(Z)            # scipy.linalg.expm(Z)

The key is the function's name and its arguments' dtype, shape, memory order and bytes; the
tag is the installation of scipy and numpy (the path, size and time of each package's
__init__.py: another version is another file). The answer is kept in the memory order scipy
gave it (eigh's vectors are Fortran-ordered), so what numpy computes from it afterwards is
the same to the last bit. CRAWLERFEED_MEMO=off computes every time.

scipy computes with one BLAS thread (crawlerfeed/blas.py), cached or not: with two, eigh's
vectors and expm of a 122 x 122 chain differ in their last bits from one thread's, so an
answer would depend on the cores, on the load and on whether scipy's own OpenBLAS was loaded
before or inside an outer one_thread().
"""

from __future__ import annotations

import hashlib
import os

import numpy as np

from .blas import one_thread
from .memo import ArrayStore


def _installation() -> str | None:
    import importlib.util

    parts = []
    for name in ("scipy", "numpy"):
        try:
            spec = importlib.util.find_spec(name)
            st = os.stat(spec.origin)
        except (ImportError, AttributeError, TypeError, ValueError, OSError):
            return None
        parts.append(f"{spec.origin}\0{st.st_mtime_ns}\0{st.st_size}")
    return "\0".join(parts)


STORE = ArrayStore("linalg", _installation)


def _key(name: str, *arrays: np.ndarray) -> str:
    """The question: the function and each argument's dtype, shape, memory order and values."""
    h = hashlib.sha256(name.encode())
    for a in arrays:
        order = "C" if a.flags.c_contiguous else "F" if a.flags.f_contiguous else "S"
        h.update(f"\0{a.dtype.str}{a.shape}{order}\0".encode())
        h.update(a.tobytes(order="A"))
    return h.hexdigest()[:40]


def eigh(a, b=None) -> tuple[np.ndarray, np.ndarray]:
    """scipy.linalg.eigh(a, b): eigenvalues w (ascending) and vectors V (V^T b V = I)."""
    args = (np.asarray(a),) if b is None else (np.asarray(a), np.asarray(b))

    def compute():
        import scipy.linalg

        with one_thread():
            return scipy.linalg.eigh(*args)
    return STORE.remembered(_key("eigh", *args), compute)


def eig(a) -> tuple[np.ndarray, np.ndarray]:
    """scipy.linalg.eig(a): eigenvalues and right eigenvectors."""
    a = np.asarray(a)

    def compute():
        import scipy.linalg

        with one_thread():
            return scipy.linalg.eig(a)
    return STORE.remembered(_key("eig", a), compute)


def expm(a) -> np.ndarray:
    """scipy.linalg.expm(a): the matrix exponential."""
    a = np.asarray(a)

    def compute():
        import scipy.linalg

        with one_thread():
            return (scipy.linalg.expm(a),)
    return STORE.remembered(_key("expm", a), compute)[0]
