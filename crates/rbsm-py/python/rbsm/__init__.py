"""rbsm: rigid-body-spring models (RBSM) of 2D continua, from Python.

The module runs the ``rbsm`` command's own code: a case (the TOML case file, or a dict with
its keys) is validated with the command's messages, tessellated and solved as ``rbsm run``
does, and the results come back as numpy arrays. Units: N, mm, MPa.

    >>> import rbsm
    >>> case = rbsm.Case.from_toml("data/cases/plate_with_hole.toml")
    >>> result = rbsm.run(case)
    >>> result["fe-rbsm"].cp_stress.shape          # (contact points, 3): sxx, syy, sxy
    >>> result.write("scratch/plate")              # the files of `rbsm run`

Contents: ``Case`` (``from_toml``, ``from_dict``, ``with_nuclei``), ``Nuclei``,
``tessellate`` -> ``Tessellation``, ``run`` -> ``Result`` of ``ModelResult``,
``kinematics()``, ``list_text()``, ``CaseError`` (a ``ValueError``). The book's chapter
"Python" lists every array with its shape and dtype.
"""

from ._rbsm import (
    Case,
    CaseError,
    ModelResult,
    Nuclei,
    Result,
    Tessellation,
    __version__,
    kinematics,
    list_text,
    run,
    tessellate,
)

__all__ = [
    "Case",
    "CaseError",
    "ModelResult",
    "Nuclei",
    "Result",
    "Tessellation",
    "__version__",
    "kinematics",
    "list_text",
    "run",
    "tessellate",
]
