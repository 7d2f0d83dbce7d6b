"""Gymnasium environments with pyRDDLGym's contract on relplan's simulator.

`RDDLEnv` takes the place of `pyRDDLGym.core.env.RDDLEnv`: the same
constructor arguments that matter for simulation, the same observation and
action spaces under the same grounded keys (``fluent___obj1__obj2``), the
same ``reset``/``step`` return values, the same action checks, and the same
horizon handling. The differences are listed in docs/python.md.
"""

from __future__ import annotations

import importlib.util
import os
from typing import Any, Dict as TDict, List, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium.spaces import Box, Dict, Discrete

from . import _relplan

_INT32 = np.iinfo(np.int32)


def _space(info: TDict[str, Any]) -> gym.Space:
    """The Gymnasium space pyRDDLGym gives a ground fluent."""
    r = info["range"]
    if r == "bool":
        return Discrete(2)
    if r in ("enum", "object"):
        return Discrete(len(info["values"]))
    low, high = info["low"], info["high"]
    if r == "real":
        return Box(np.array([low]), np.array([high]), dtype=np.float32)
    # int: a Discrete from low to high, clipped to the 32-bit range as
    # pyRDDLGym clips it.
    low = max(low, _INT32.min)
    high = min(high, _INT32.max)
    return Discrete(int(high - low + 1), start=int(low))


def _spaces(infos: Sequence[TDict[str, Any]]) -> Dict:
    d = Dict()
    for info in infos:
        d[info["key"]] = _space(info)
    return d


def resolve(domain: str, instance: Union[str, int, None]) -> Tuple[List[str], Optional[str]]:
    """The files of `domain` and `instance` as `make` reads them: two paths
    to RDDL files, or (when the `rddlrepository` package is installed) a
    problem name such as ``"SysAdmin_MDP_ippc2011"`` and an instance number.
    A folder (or a file holding the domain and its instances) is read whole,
    with `instance` naming the RDDL instance block."""
    domain = os.fspath(domain)
    if isinstance(instance, int):
        instance = str(instance)
    if os.path.isdir(domain):
        return [domain], None if instance is None else str(instance)
    if os.path.isfile(domain):
        if instance is not None and os.path.isfile(os.fspath(instance)):
            return [domain, os.fspath(instance)], None
        return [domain], None if instance is None else str(instance)
    if instance is not None and os.path.isfile(os.fspath(instance)):
        raise ValueError(
            f"domain and instance must both be paths to RDDL files or neither, "
            f"but got {domain} and {instance}"
        )
    if importlib.util.find_spec("rddlrepository") is None:
        raise FileNotFoundError(
            f"{domain} is not a file, and rddlrepository (for problem names) "
            f"is not installed: pip install rddlrepository"
        )
    from rddlrepository import RDDLRepoManager  # type: ignore

    info = RDDLRepoManager().get_problem(domain)
    return [info.get_domain(), info.get_instance(instance)], None


class RDDLEnv(gym.Env):
    """An RDDL instance as a Gymnasium environment, stepped by relplan.

    :param domain: path to the domain file (or a folder, or an rddlrepository
        problem name)
    :param instance: path to the instance file (or an instance name within
        the files, or an rddlrepository instance number)
    :param enforce_action_constraints: raise `PreconditionError` when an
        action breaks an action precondition (pyRDDLGym's default, off,
        simulates such actions anyway)
    :param enforce_action_count_non_bool: count real- and int-valued actions
        against max-nondef-actions too (pyRDDLGym's default, on)
    :param vectorized: pyRDDLGym's tensor form; not supported (an error)

    pyRDDLGym's other arguments (backend, logging paths) concern its own
    machinery and are accepted and ignored.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        domain: str,
        instance: Union[str, int, None] = None,
        enforce_action_constraints: bool = False,
        enforce_action_count_non_bool: bool = True,
        vectorized: bool = False,
        **_machinery: Any,
    ) -> None:
        super().__init__()
        if vectorized:
            raise NotImplementedError(
                "vectorized=True (pyRDDLGym's tensor observations) is not supported; "
                "relplan.make_vec steps many environments at once instead"
            )
        self.vectorized = False
        files, name = resolve(domain, instance)
        self.domain_text = domain
        self.instance_text = instance
        self.enforce_action_constraints = enforce_action_constraints
        self.enforce_count_non_bool = enforce_action_count_non_bool
        self._env = _relplan.Env(
            files,
            name,
            enforce_action_constraints=enforce_action_constraints,
            enforce_action_count_non_bool=enforce_action_count_non_bool,
        )
        task = self._env.task()
        self.task = task
        # pyRDDLGym: horizon, discount and max_allowed_actions (the number of
        # actions when there is no limit).
        self.horizon = task.horizon
        self.discount = task.discount
        actions = task.action_fluents()
        self.max_allowed_actions = (
            task.max_nondef_actions if task.max_nondef_actions is not None else len(actions)
        )
        self.observation_space = _spaces(task.state_fluents())
        self.action_space = _spaces(actions)
        self._noop_actions = {a["key"]: a["default"] for a in actions}
        self.state: Optional[TDict[str, Any]] = None
        self.trial = 0
        self.timestep = 0
        self.done = False

    def seed(self, seed: Optional[int] = None) -> List[Optional[int]]:
        """Reseeds the simulator (pyRDDLGym's `seed`)."""
        if seed is not None:
            self._env.reset(seed=seed)
        return [seed]

    def reset(
        self, seed: Optional[int] = None, options: Optional[Any] = None
    ) -> Tuple[TDict[str, Any], TDict[str, Any]]:
        """Starts an episode: (observation, info)."""
        obs = self._env.reset(seed=seed)
        self.state = obs
        self.trial += 1
        self.timestep = 0
        self.done = self._env.done
        return obs, {}

    def step(self, actions: TDict[str, Any]) -> Tuple[TDict[str, Any], float, bool, bool, TDict[str, Any]]:
        """One step: (observation, reward, terminated, truncated, info).
        `actions` names the actions not at their default; truncated is true
        at the horizon and when the next state breaks a state invariant."""
        obs, reward, terminated, truncated = self._env.step(actions)
        self.state = obs
        self.timestep = self._env.timestep
        self.done = self._env.done
        return obs, reward, terminated, truncated, {}

    def render(self, to_display: bool = True) -> None:
        """relplan draws nothing (pyRDDLGym's visualisers need pygame)."""
        return None

    def close(self) -> None:
        pass

    @property
    def noop_actions(self) -> TDict[str, Any]:
        """Every action at its default."""
        return dict(self._noop_actions)


def make(domain: str, instance: Union[str, int, None] = None, **options: Any) -> RDDLEnv:
    """A Gymnasium environment, as `pyRDDLGym.make(domain, instance)` makes
    one: `domain` and `instance` are two paths to RDDL files, or an
    rddlrepository problem name and instance number. `options` are
    `RDDLEnv`'s (enforce_action_constraints, enforce_action_count_non_bool);
    pyRDDLGym's that only concern its own machinery (backend, logging,
    vectorized) are accepted and ignored."""
    return RDDLEnv(domain, instance, **options)


class RDDLVecEnv(gym.vector.VectorEnv):
    """`num_envs` copies of one instance stepped together in Rust, with
    Gymnasium's vector API: observations are a dict of arrays (one entry per
    copy, keyed as `RDDLEnv`'s), actions a dict of arrays (keys left out
    take their defaults), rewards and the terminated/truncated flags arrays.
    A copy whose episode ended is reset by the next `step` (Gymnasium's
    next-step autoreset), which reports reward 0 for it.

    `observation_matrix()` and `step_matrix()` skip the dicts: a float64
    array of shape (num_envs, fluents) in `state_keys` and `action_keys`
    order."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        domain: str,
        instance: Union[str, int, None] = None,
        num_envs: int = 1,
        enforce_action_count_non_bool: bool = True,
    ) -> None:
        files, name = resolve(domain, instance)
        self._env = _relplan.VecEnv(files, name, num_envs, enforce_action_count_non_bool)
        task = self._env.task()
        self.task = task
        self.num_envs = num_envs
        states, actions = task.state_fluents(), task.action_fluents()
        self.state_keys = [f["key"] for f in states]
        self.action_keys = [f["key"] for f in actions]
        self._action_pos = {k: i for i, k in enumerate(self.action_keys)}
        self._noop = np.array([float(a["default_value"]) for a in actions])
        self.single_observation_space = _spaces(states)
        self.single_action_space = _spaces(actions)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.horizon = task.horizon
        self.discount = task.discount
        self._matrix = np.zeros((num_envs, len(self.state_keys)))

    def _states(self, raw: bytes) -> np.ndarray:
        self._matrix = np.frombuffer(raw, dtype=np.float64).reshape(self.num_envs, len(self.state_keys))
        return self._matrix

    def _obs(self) -> TDict[str, np.ndarray]:
        return {k: self._matrix[:, j] for j, k in enumerate(self.state_keys)}

    def reset(self, *, seed: Optional[int] = None, options: Optional[Any] = None):
        """Resets every copy (copy i seeded with seed + i): (observations, {})."""
        self._states(self._env.reset(seed=seed))
        return self._obs(), {}

    def observation_matrix(self) -> np.ndarray:
        """The states as one float64 array (num_envs, len(state_keys))."""
        return self._matrix

    def step_matrix(self, actions: np.ndarray):
        """One step from a float64 action array (num_envs, len(action_keys)):
        (state array, rewards, terminated, truncated)."""
        a = np.ascontiguousarray(actions, dtype=np.float64)
        raw, rew, term, trunc = self._env.step(a.tobytes())
        return (
            self._states(raw),
            np.frombuffer(rew, dtype=np.float64),
            np.frombuffer(term, dtype=np.uint8).astype(bool),
            np.frombuffer(trunc, dtype=np.uint8).astype(bool),
        )

    def step(self, actions: TDict[str, Any]):
        """One step of every copy: (observations, rewards, terminated, truncated, {})."""
        a = np.tile(self._noop, (self.num_envs, 1))
        for k, v in actions.items():
            j = self._action_pos.get(k)
            if j is None:
                raise _relplan.InvalidActionError(f"{k} is not an action of {self.task.instance}")
            a[:, j] = np.asarray(v, dtype=np.float64).reshape(-1)
        _, rew, term, trunc = self.step_matrix(a)
        return self._obs(), rew, term, trunc, {}

    def close(self, **kwargs: Any) -> None:
        pass


def make_vec(domain: str, instance: Union[str, int, None] = None, num_envs: int = 1, **options: Any) -> RDDLVecEnv:
    """`num_envs` copies of an instance stepped together (see `RDDLVecEnv`)."""
    return RDDLVecEnv(domain, instance, num_envs=num_envs, **options)
