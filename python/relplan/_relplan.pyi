"""Type stubs of relplan's extension module (the Rust side of the package)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

__version__: str

class RelplanError(Exception):
    """An error of relplan."""

class LoadError(RelplanError):
    """The files could not be read, checked or grounded (the message has the diagnostics)."""

class InvalidActionError(RelplanError):
    """An unknown action name, a value outside the action's range, or more
    non-default actions than max-nondef-actions allows."""

class PreconditionError(RelplanError):
    """An action precondition is violated (with enforce_action_constraints)."""

class EpisodeEndedError(RelplanError):
    """step() after the episode ended; call reset() first."""

class Diagnostic:
    """One diagnostic of the checker."""

    code: str
    """Its code, such as ``E0109`` (``rddl-check --explain CODE`` explains it)."""
    severity: str
    """``"error"`` or ``"warning"``."""
    message: str
    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    label: Optional[str]
    """What it says at the place it points to."""
    help: Optional[str]
    notes: List[str]

class Task:
    """A grounded task."""

    @property
    def domain(self) -> str: ...
    @property
    def instance(self) -> str: ...
    @property
    def horizon(self) -> Optional[int]:
        """The horizon (None: no fixed horizon)."""
    @property
    def discount(self) -> float: ...
    @property
    def max_nondef_actions(self) -> Optional[int]:
        """max-nondef-actions (None: no limit)."""
    def state_fluents(self) -> List[Dict[str, Any]]:
        """The ground state fluents: key (pyRDDLGym's grounded name), name,
        fluent, args, range, type, default, low and high (from the state
        invariants), values (of an object or enum type)."""
    def action_fluents(self) -> List[Dict[str, Any]]:
        """The ground action fluents (bounds from the action preconditions)."""
    def interm_fluents(self) -> List[Dict[str, Any]]:
        """The ground interm fluents, in the order they are computed."""
    def initial_state(self) -> List[float]:
        """The initial state, in the order of state_fluents()."""
    def to_json(self) -> str:
        """The task file (docs/ground-task.md) as JSON text."""

class Env:
    """One environment (wrapped by relplan.RDDLEnv)."""

    def __init__(
        self,
        files: Sequence[str],
        instance: Optional[str] = None,
        enforce_action_constraints: bool = False,
        enforce_action_count_non_bool: bool = True,
    ) -> None: ...
    def reset(self, seed: Optional[int] = None) -> Dict[str, Any]:
        """Starts an episode; seed reseeds the simulator. Returns the observation."""
    def step(self, actions: Dict[str, Any]) -> Tuple[Dict[str, Any], float, bool, bool]:
        """One step: (observation, reward, terminated, truncated)."""
    def state_vector(self) -> List[float]: ...
    @property
    def timestep(self) -> int: ...
    @property
    def done(self) -> bool: ...
    def task(self) -> Task: ...

class VecEnv:
    """num_envs copies of an instance stepped together (wrapped by relplan.RDDLVecEnv).
    States and actions cross as bytes of little-endian float64, one row per copy."""

    def __init__(
        self,
        files: Sequence[str],
        instance: Optional[str] = None,
        num_envs: int = 1,
        enforce_action_count_non_bool: bool = True,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    def reset(self, seed: Optional[int] = None) -> bytes:
        """Resets every copy (copy i seeded with seed + i); returns the states."""
    def step(self, actions: bytes) -> Tuple[bytes, bytes, bytes, bytes]:
        """One step of every copy: (states, rewards, terminated, truncated)."""
    def task(self) -> Task: ...

class Agent:
    """A relplan planner as an agent (wrapped by the classes of relplan.agents)."""

    def __init__(
        self,
        files: Sequence[str],
        instance: Optional[str] = None,
        planner: str = "uct",
        time_per_decision: Optional[float] = None,
        iterations: Optional[int] = None,
        seed: Optional[int] = None,
    ) -> None: ...
    def begin_episode(self) -> None: ...
    def act(self, observation: Dict[str, Any], steps_left: int) -> Dict[str, Any]:
        """The actions not at their default for the observation, with
        steps_left steps to go. Releases the GIL while it plans."""
    def last_decision(self) -> Optional[str]: ...

def load(files: Sequence[str], instance: Optional[str] = None) -> Task:
    """Checks and grounds an instance."""

def check(paths: Sequence[str], warnings: bool = True) -> List[Diagnostic]:
    """Checks files and folders as rddl-check does."""

def planners() -> List[str]:
    """The names of relplan's planners."""

def convert(files: Sequence[str], to: str, instance: Optional[str] = None) -> List[Tuple[str, str]]:
    """Translates as relplan convert does: (file name, text) pairs."""

def record(
    files: Sequence[str],
    path: str,
    instance: Optional[str] = None,
    steps: int = 1000,
    policy: Optional[str] = None,
    seed: int = 0,
) -> int:
    """Records experiences into path as JSON lines; returns how many."""

def learn(
    experiences: str,
    learner: str = "pasula",
    skeleton: Optional[Sequence[str]] = None,
    format: str = "rules",
    alpha: Optional[float] = None,
) -> str:
    """Learns rules (pasula) or an RDDL domain (lfit) from experiences; returns the text."""
