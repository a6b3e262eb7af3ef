"""What every figure shares: matplotlib on the Agg backend, an atomic PNG save, and a
snapshot of the target coloured by a field."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io import files as io  # noqa: E402


def _save(fig, path):
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def target_field(path, x, values, label: str, title: str, outline=None, cmap="viridis", mm=True,
                 vmin=None, vmax=None):
    """A snapshot of target particles coloured by a field, with an optional body outline."""
    s = 1e3 if mm else 1.0
    fig, ax = plt.subplots(figsize=(10, 5))
    ms = float(np.clip(12000.0 / max(x.shape[1], 1), 0.5, 12.0))
    sc = ax.scatter(x[0] * s, x[1] * s, c=values, s=ms, cmap=cmap, vmin=vmin, vmax=vmax, linewidths=0)
    if outline is not None:
        o = np.concatenate([outline, outline[:, :1]], axis=1)
        ax.plot(o[0] * s, o[1] * s, "k-", lw=1)
    fig.colorbar(sc, ax=ax, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)" if mm else "x")
    ax.set_ylabel("y (mm)" if mm else "y")
    ax.set_title(title)
    fig.tight_layout()
    _save(fig, path)
