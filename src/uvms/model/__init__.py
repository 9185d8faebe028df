"""UVMS dynamics models derived by Lagrange and compiled to Numba kernels.

``paper_4dof()`` is the paper's 4-DOF case study (Section 5, READING.md §2),
``paper_8dof()`` its 8-DOF model (Section 2), and ``build_model()`` derives a
model of any vehicle + DH manipulator described by a ``UVMSDescription``.
See ``docs/model.md`` for the conventions.
"""

from uvms.model.model import Model, ModelKernels
from uvms.model.paper4 import Paper4DOFParams, paper_4dof

__all__ = ["Model", "ModelKernels", "Paper4DOFParams", "paper_4dof"]
