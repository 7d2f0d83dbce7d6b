"""relplan's planners and baselines as agents with pyRDDLGym's interface.

An agent is built on the same files as the environment it acts in (or on
the environment itself, relplan's or pyRDDLGym's: both keep the paths they
were made from) and chooses the actions of a state with `sample_action`,
as pyRDDLGym's agents do; `evaluate` runs episodes as pyRDDLGym's
`BaseAgent.evaluate` does and returns the same summary.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Union

import numpy as np

from . import _relplan
from .env import resolve


def _files_of(env_or_domain: Any, instance: Union[str, int, None]):
    # relplan's and pyRDDLGym's environments both keep what they were made
    # from as `domain_text` and `instance_text`.
    if hasattr(env_or_domain, "domain_text") and hasattr(env_or_domain, "instance_text"):
        return resolve(env_or_domain.domain_text, env_or_domain.instance_text)
    return resolve(os.fspath(env_or_domain), instance)


class Agent:
    """A relplan planner as an agent.

    :param env_or_domain: an environment (relplan's or pyRDDLGym's) or the
        path of the domain file
    :param instance: the instance file, when a domain path is given
    :param planner: one of `relplan.planners()`
    :param time_per_decision: seconds per decision (searching planners)
    :param iterations: trials per decision instead of a time budget
    :param seed: seeds the agent's own random choices
    """

    use_tensor_obs = False
    planner = "uct"

    def __init__(
        self,
        env_or_domain: Any,
        instance: Union[str, int, None] = None,
        *,
        planner: Optional[str] = None,
        time_per_decision: Optional[float] = None,
        iterations: Optional[int] = None,
        seed: Optional[int] = None,
    ) -> None:
        files, name = _files_of(env_or_domain, instance)
        self.planner = planner or type(self).planner
        self._agent = _relplan.Agent(
            files,
            name,
            planner=self.planner,
            time_per_decision=time_per_decision,
            iterations=iterations,
            seed=seed,
        )
        task = _relplan.load(files, name)
        self.horizon = task.horizon
        self._step = 0

    def reset(self) -> None:
        """Prepares the agent for a new episode."""
        self._step = 0
        self._agent.begin_episode()

    def sample_action(self, state: Dict[str, Any]) -> Dict[str, Any]:
        """The actions for `state` (an observation dict): the actions not at
        their default. Counts the steps since `reset` to know how many are
        left (without `reset`, episodes are taken to last the horizon)."""
        if self.horizon is None:
            left = 1 << 30
        else:
            left = self.horizon - (self._step % self.horizon)
        self._step += 1
        return self._agent.act(state, left)

    def last_decision(self) -> Optional[str]:
        """What the last decision's search did, as JSON text."""
        return self._agent.last_decision()

    def evaluate(
        self,
        env: Any,
        episodes: int = 1,
        verbose: bool = False,
        render: bool = False,
        seed: Optional[int] = None,
    ) -> Dict[str, float]:
        """Runs `episodes` episodes in `env` as pyRDDLGym's
        `BaseAgent.evaluate` does (seeding the first reset only) and returns
        the mean, median, min, max and std of the discounted returns."""
        gamma = env.discount
        history = np.zeros((episodes,))
        for episode in range(episodes):
            total, discount = 0.0, 1.0
            self.reset()
            state, _ = env.reset(seed=seed)
            # An instance without a fixed horizon runs until it terminates.
            steps = env.horizon if env.horizon is not None else 1 << 62
            for _ in range(steps):
                action = self.sample_action(state)
                state, reward, terminated, truncated, _ = env.step(action)
                total += reward * discount
                discount *= gamma
                if verbose:
                    print(f"action = {action}, reward = {reward}")
                if terminated or truncated:
                    break
            history[episode] = total
            seed = None
        return {
            "mean": np.mean(history),
            "median": np.median(history),
            "min": np.min(history),
            "max": np.max(history),
            "std": np.std(history),
        }


class UCT(Agent):
    """DP-UCT as PROST ran it at IPPC 2014 (relplan's `uct`)."""

    planner = "uct"


class MCUCT(Agent):
    """Plain UCT with Monte-Carlo backups (relplan's `mc-uct`)."""

    planner = "mc-uct"


class ValueIteration(Agent):
    """Exact finite-horizon value iteration (small instances)."""

    planner = "vi"


class PRADA(Agent):
    """PRADA (the thesis's chapter 3) on the task's DBN."""

    planner = "prada"


class Random(Agent):
    """Uniform over noop and the legal action sets (rddlsim's RandomBoolPolicy);
    real- and int-valued actions within their bounds."""

    planner = "random"


class Noop(Agent):
    """Every action at its default."""

    planner = "noop"
