"""Build a :class:`~uvms.model.model.Model` from a :class:`UVMSDescription`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from uvms.errors import ConfigError
from uvms.model.description import VEHICLE_COORDINATES, UVMSDescription
from uvms.model.model import Model, get_structure

if TYPE_CHECKING:
    from uvms.model.symbolic import SymbolicModel

#: Modules whose code the derivation of a description runs (beyond
#: :data:`uvms.model.model.DERIVATION_DEPS`): their digests key the cache.
BUILDER_DEPS = ("uvms.model.builder", "uvms.model.description")


def build_model(desc: UVMSDescription, params: Any = None) -> Model:
    """Derive (or load from the cache) and compile the model of a UVMS.

    Parameters
    ----------
    desc : UVMSDescription
        The system; its structure keys the cache, its values fill ``p``.
    params : object, optional
        Parameter object stored as ``Model.params`` (must provide
        ``runtime_values()``, and ``replace(**changes)`` for
        ``with_params``; a ``description()`` method if it is not a
        ``UVMSDescription`` itself); default ``desc`` itself.

    Returns
    -------
    Model
    """
    if not isinstance(desc, UVMSDescription):
        raise ConfigError("description", f"must be a UVMSDescription, got {type(desc).__name__}")
    angular = tuple(c not in VEHICLE_COORDINATES[:3] for c in desc.coordinates)

    def _derive() -> SymbolicModel:
        from uvms.model.builder import derive  # SymPy only when deriving

        return derive(desc)

    st = get_structure(desc.structure(), _derive, angular, deps=BUILDER_DEPS)
    return Model(st, desc if params is None else params, rebuild=_rebuild)


def _rebuild(params: Any) -> Model:
    """The model of a parameter object whose structure changed (``Model.with_params``)."""
    desc = params.description() if hasattr(params, "description") else params
    return build_model(desc, params=params)
