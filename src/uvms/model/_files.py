"""File handling of generated model modules (no SymPy: used on every cached load)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

from uvms import fileio
from uvms.fileio import write_text_atomic

#: Bump when the generated code changes shape, so old cache files are ignored.
CODEGEN_VERSION = 4

KERNEL_NAMES = (
    "mass_matrix",
    "coriolis",
    "coriolis_matrix",
    "drag",
    "restoring",
    "forward_dynamics",
    "kinetic_energy",
    "potential_energy",
)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``.

    Parameters
    ----------
    path : pathlib.Path
        Destination.
    text : str
        Content.
    """
    write_text_atomic(path, text)


def import_generated(path: Path, module_name: str) -> ModuleType:
    """Import (once per process) a generated kernel module from ``path``.

    Parameters
    ----------
    path : pathlib.Path
        The ``.py`` file.
    module_name : str
        Name under which it is registered in ``sys.modules``.

    Returns
    -------
    module
    """
    return fileio.import_generated(path, module_name)
