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
from ._relplan import convert as _convert
from ._relplan import learn as _learn
from ._relplan import record as _record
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


def convert(paths, to: str, instance: _Optional[str] = None) -> "dict[str, str]":
    """Translates as `relplan convert` does: PPDDL problems to RDDL
    (``to="rddl"``) or an RDDL instance to PPDDL (``to="ppddl"``). Returns
    {file name: text}; nothing is written."""
    if isinstance(paths, (str, _os.PathLike)):
        paths = [paths]
    return dict(_convert([_os.fspath(p) for p in paths], to, instance))


def record(domain: str, instance=None, *, path, steps: int = 1000, policy: _Optional[str] = None, seed: int = 0) -> int:
    """Records `steps` experiences (s, a, s') into `path` as JSON lines, as
    `relplan record` does: with a baseline policy ("noop", "random",
    "random-concurrent"), or with policy=None the thesis's random
    experiences. `domain` and `instance` as for `make`. Returns the count."""
    files, name = resolve(domain, instance)
    return _record(files, _os.fspath(path), name, steps, policy, seed)


def learn(experiences, learner: str = "pasula", skeleton=None, format: str = "rules", alpha: _Optional[float] = None) -> str:
    """Learns a model from experiences (a JSON-lines file, as `record`
    writes) as `relplan learn` does and returns its text: NDR rules
    (learner="pasula"; format "rules", "ppddl", or "rddl" into the
    `skeleton` domain), or an RDDL domain (learner="lfit", the thesis's
    learner, which needs `skeleton`: the domain file whose types, fluents
    and reward it keeps)."""
    if isinstance(skeleton, (str, _os.PathLike)):
        skeleton = [skeleton]
    sk = None if skeleton is None else [_os.fspath(p) for p in skeleton]
    return _learn(_os.fspath(experiences), learner, sk, format, alpha)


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
    "convert",
    "learn",
    "record",
    "load",
    "make",
    "make_vec",
    "planners",
]
