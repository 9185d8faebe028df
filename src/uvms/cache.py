"""Where uvms keeps derived and compiled artefacts between processes.

The folder is ``$UVMS_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/uvms``, else
``~/.cache/uvms``.  Everything in it can be deleted at any time: it is rebuilt
on demand (model derivations, generated Numba modules).
"""

from __future__ import annotations

import os
from pathlib import Path

from uvms import __version__


def cache_dir(*parts: str) -> Path:
    """Return (and create) a folder inside the uvms cache.

    Parameters
    ----------
    *parts : str
        Sub-folder names, e.g. ``cache_dir("models")``.

    Returns
    -------
    pathlib.Path
        The folder, versioned by the uvms version so that an upgrade never
        loads artefacts written by an older release.
    """
    root = os.environ.get("UVMS_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "uvms"
    path = base / f"v{__version__}"
    for p in parts:
        path = path / p
    path.mkdir(parents=True, exist_ok=True)
    return path
