"""Small array helpers shared by the numeric models."""
import numpy as np


def as_points(x, name="points"):
    """Return an (N, 3) float64 array of x and whether x was a single (3,) vector."""
    x = np.asarray(x, dtype=float)
    if x.shape == (3,):
        return x.reshape(1, 3), True
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (N, 3), got {x.shape}")
    return x, False


def row_norm(x):
    """Euclidean norm over the last axis."""
    return np.sqrt(np.einsum("...i,...i->...", x, x))
