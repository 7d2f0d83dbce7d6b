"""relplan: relational probabilistic planning from Python.

`relplan.make(domain, instance)` is a drop-in for `pyRDDLGym.make`: the
same spaces, keys and step contract, on relplan's simulator. The planners
are agents in `relplan.agents`; `relplan.check` is `rddl-check`;
`relplan.load` grounds an instance into a `Task`.
"""

from . import agents
from ._relplan import (
    Diagnostic,
    EpisodeEndedError,
    InvalidActionError,
    LoadError,
    PreconditionError,
    RelplanError,
    Task,
    __version__,
    planners,
)
from ._relplan import check as _check
from ._relplan import load as _load
from .env import RDDLEnv, RDDLVecEnv, make, make_vec, resolve

import os as _os
from typing import List as _List, Optional as _Optional, Sequence as _Sequence, Union as _Union


def check(paths: _Union[str, "_os.PathLike[str]", _Sequence[_Union[str, "_os.PathLike[str]"]]], warnings: bool = True) -> _List[Diagnostic]:
    """Checks RDDL and PPDDL files and folders as `rddl-check` does and
    returns every diagnostic (code, severity, message, file, line, column,
    help). A path that does not exist raises `OSError`."""
    if isinstance(paths, (str, _os.PathLike)):
        paths = [paths]
    return _check([_os.fspath(p) for p in paths], warnings)


def load(domain: str, instance: _Union[str, int, None] = None) -> Task:
    """Checks and grounds an instance; `domain` and `instance` as for `make`."""
    files, name = resolve(domain, instance)
    return _load(files, name)


__all__ = [
    "Diagnostic",
    "EpisodeEndedError",
    "InvalidActionError",
    "LoadError",
    "PreconditionError",
    "RDDLEnv",
    "RDDLVecEnv",
    "RelplanError",
    "Task",
    "agents",
    "check",
    "load",
    "make",
    "make_vec",
    "planners",
]
