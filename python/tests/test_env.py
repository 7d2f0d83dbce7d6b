"""relplan's environments against pyRDDLGym's own, on files neither wrote."""

import math
import os
import pathlib

import numpy as np
import pytest

import relplan
from conftest import CORPUS, pyrddlgym

# Instance 1 of every IPPC 2011 and 2014 MDP domain, and of the IPPC 2023
# domains, as (domain file, instance file).
IPPC_2011_2014 = sorted(
    (d / "domain.rddl", d / "instance1.rddl")
    for year in ("ippc2011", "ippc2014")
    for d in (CORPUS / "rddl" / year).glob("*/mdp")
    if (d / "instance1.rddl").exists()
)
IPPC_2018 = sorted(
    (d / "domain.rddl", d / "instance1.rddl")
    for d in list((CORPUS / "rddl-newer" / "ippc2018").glob("*")) + list((CORPUS / "rddl-newer" / "ippc2018").glob("*/p1"))
    if (d / "instance1.rddl").exists()
)
IPPC_2023 = sorted(
    (d / "domain.rddl", d / "instance1.rddl")
    for d in (CORPUS / "rddl-newer" / "ippc2023").glob("*")
    if (d / "instance1.rddl").exists()
)


def both(domain, instance, **kw):
    py = pyrddlgym()
    try:
        theirs = py.make(str(domain), str(instance), **kw)
    except Exception as e:  # a file pyRDDLGym cannot read
        return None, e
    return theirs, relplan.make(str(domain), str(instance), **kw)


def test_the_corpus_is_there():
    assert len(IPPC_2011_2014) >= 12, IPPC_2011_2014
    assert len(IPPC_2018) == 8, IPPC_2018
    assert len(IPPC_2023) == 8, IPPC_2023


def _id(p):
    # ippc2011-sysadmin, ippc2023-hvac; the instance file's id is empty.
    if p.name != "domain.rddl":
        return "1"
    d = p.parent.parent if p.parent.name in ("mdp", "p1") else p.parent
    return f"{d.parent.name}-{d.name}"


@pytest.mark.parametrize("domain,instance", IPPC_2011_2014 + IPPC_2018 + IPPC_2023, ids=_id)
def test_spaces_and_keys_equal_pyrddlgyms(domain, instance):
    theirs, ours = both(domain, instance)
    if theirs is None:
        pytest.skip(f"pyRDDLGym does not read it: {ours}")
    assert list(ours.observation_space.keys()) == list(theirs.observation_space.keys())
    assert list(ours.action_space.keys()) == list(theirs.action_space.keys())
    for k, space in theirs.observation_space.items():
        assert repr(ours.observation_space[k]) == repr(space), k
    for k, space in theirs.action_space.items():
        assert repr(ours.action_space[k]) == repr(space), k
    assert ours.horizon == theirs.horizon
    assert ours.discount == theirs.discount
    assert ours.max_allowed_actions == theirs.max_allowed_actions
    # The observation of the initial state: same keys, same values, same types.
    o1, _ = ours.reset(seed=1)
    o2, _ = theirs.reset(seed=1)
    assert list(o1) == list(o2)
    for k in o2:
        assert type(o1[k]) is type(o2[k]), (k, type(o1[k]), type(o2[k]))
        if isinstance(o2[k], str):
            assert o1[k] == o2[k], k
        else:
            assert math.isclose(float(o1[k]), float(o2[k]), rel_tol=1e-9, abs_tol=1e-9), k


def returns(env, agent, episodes, seed):
    out = []
    for e in range(episodes):
        state, _ = env.reset(seed=seed + e)
        total, disc = 0.0, 1.0
        for _ in range(env.horizon):
            state, r, term, trunc, _ = env.step(agent.sample_action(state))
            total += disc * r
            disc *= env.discount
            if term or trunc:
                break
        out.append(total)
    return np.array(out)


@pytest.mark.parametrize(
    "domain,instance",
    [
        (CORPUS / "rddl/ippc2011/sysadmin/mdp/domain.rddl", CORPUS / "rddl/ippc2011/sysadmin/mdp/instance1.rddl"),
        (CORPUS / "rddl/ippc2011/elevators/mdp/domain.rddl", CORPUS / "rddl/ippc2011/elevators/mdp/instance1.rddl"),
        (CORPUS / "rddl-newer/ippc2023/reservoir/domain.rddl", CORPUS / "rddl-newer/ippc2023/reservoir/instance1.rddl"),
        (CORPUS / "rddl-newer/ippc2023/marsrover/domain.rddl", CORPUS / "rddl-newer/ippc2023/marsrover/instance1.rddl"),
    ],
    ids=["sysadmin1", "elevators1", "reservoir1", "marsrover1"],
)
def test_pyrddlgyms_own_random_agent_scores_the_same_in_both(domain, instance):
    """An agent loop written for pyRDDLGym (its own RandomAgent) runs
    unchanged on relplan's environment, and the mean returns agree within
    4 standard errors of the difference."""
    pyrddlgym()
    from pyRDDLGym.core.policy import RandomAgent

    theirs, ours = both(domain, instance)
    n = 60
    r_theirs = returns(theirs, RandomAgent(theirs.action_space, num_actions=theirs.max_allowed_actions, seed=1), n, 1)
    r_ours = returns(ours, RandomAgent(ours.action_space, num_actions=ours.max_allowed_actions, seed=2), n, 1000)
    se = math.sqrt(r_theirs.var(ddof=1) / n + r_ours.var(ddof=1) / n)
    assert abs(r_theirs.mean() - r_ours.mean()) <= 4 * se + 1e-9 * abs(r_theirs.mean()), (
        r_theirs.mean(), r_ours.mean(), se)


def test_a_deterministic_domain_gives_the_same_states():
    """HVAC (IPPC 2023) is deterministic: a fixed action sequence from the
    initial state gives the same states and rewards in both."""
    d = CORPUS / "rddl-newer/ippc2023/hvac"
    theirs, ours = both(d / "domain.rddl", d / "instance1.rddl")
    o1, _ = ours.reset(seed=3)
    o2, _ = theirs.reset(seed=3)
    rng = np.random.default_rng(5)
    keys = list(ours.action_space.keys())
    for t in range(30):
        act = {}
        for k in keys:
            sp = ours.action_space[k]
            lo = max(float(sp.low[0]), 0.0)
            hi = min(float(sp.high[0]), lo + 10.0)
            act[k] = float(rng.uniform(lo, hi))
        o1, r1, *_ = ours.step(act)
        o2, r2, *_ = theirs.step(act)
        assert math.isclose(r1, r2, rel_tol=1e-9, abs_tol=1e-6), (t, r1, r2)
        for k in o2:
            assert math.isclose(float(o1[k]), float(o2[k]), rel_tol=1e-9, abs_tol=1e-9), (t, k)


def test_seeds_reproduce_and_differ():
    d = CORPUS / "rddl/ippc2011/sysadmin/mdp"
    env = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))

    def run(seed):
        obs, _ = env.reset(seed=seed)
        seen = []
        for _ in range(env.horizon):
            obs, r, term, trunc, _ = env.step({})
            seen.append((r, tuple(bool(v) for v in obs.values())))
            if term or trunc:
                break
        return seen

    assert run(7) == run(7)
    assert run(7) != run(8)


def test_the_horizon_truncates_and_a_finished_episode_refuses_steps():
    d = CORPUS / "rddl/ippc2011/sysadmin/mdp"
    env = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    env.reset(seed=1)
    flags = [env.step({})[3] for _ in range(env.horizon)]
    assert flags[-1] and not any(flags[:-1])
    with pytest.raises(relplan.EpisodeEndedError):
        env.step({})


def test_actions_are_checked_as_pyrddlgym_checks_them():
    d = CORPUS / "rddl/ippc2011/sysadmin/mdp"
    env = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    env.reset(seed=1)
    with pytest.raises(relplan.InvalidActionError, match="at most 1 non-default"):
        env.step({"reboot___c1": True, "reboot___c2": True})
    with pytest.raises(relplan.InvalidActionError, match="did you mean reboot___c1"):
        env.step({"reboot___cl": True})
    env.step({"reboot___c1": True})
    # An action precondition, enforced only when asked for.
    d = CORPUS / "rddl-newer/ippc2023/reservoir"
    loose = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    strict = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"), enforce_action_constraints=True)
    loose.reset(seed=1)
    strict.reset(seed=1)
    loose.step({"release___t1": -5.0})
    with pytest.raises(relplan.PreconditionError, match="release"):
        strict.step({"release___t1": -5.0})


def test_names_from_rddlrepository():
    pytest.importorskip("rddlrepository")
    if not os.environ.get("RELPLAN_REQUIRE_PYRDDLGYM"):
        pytest.importorskip("rddlrepository")
    env = relplan.make("SysAdmin_MDP_ippc2011", 1)
    theirs = pyrddlgym().make("SysAdmin_MDP_ippc2011", "1")
    assert list(env.action_space.keys()) == list(theirs.action_space.keys())
    assert "reboot___c1" in env.action_space.keys()


@pytest.mark.parametrize("n", [4, 130])
def test_the_vector_env_steps_like_single_envs(n):
    """Copy i of a vector environment seeded with s is the single
    environment seeded with s + i, step for step (130 copies are stepped
    on two threads where there are two cores; the copies checked sit on
    both sides of the split)."""
    d = CORPUS / "rddl/ippc2011/sysadmin/mdp"
    files = (str(d / "domain.rddl"), str(d / "instance1.rddl"))
    vec = relplan.make_vec(*files, num_envs=n)
    watched = sorted({0, 1, n // 2 - 1, n // 2, n // 2 + 1, n - 1})
    singles = {i: relplan.make(*files) for i in watched}
    obs, _ = vec.reset(seed=20)
    for i, env in singles.items():
        o, _ = env.reset(seed=20 + i)
        assert [bool(v) for v in o.values()] == [bool(obs[k][i]) for k in o]
    rng = np.random.default_rng(1)
    keys = vec.action_keys
    for t in range(vec.horizon):
        which = rng.integers(-1, len(keys), size=n)
        acts = {k: np.array([1.0 if which[i] == j else 0.0 for i in range(n)]) for j, k in enumerate(keys)}
        obs, rew, term, trunc, _ = vec.step(acts)
        for i, env in singles.items():
            a = {keys[which[i]]: True} if which[i] >= 0 else {}
            o, r, te, tr, _ = env.step(a)
            assert r == rew[i], (t, i)
            assert (te, tr) == (term[i], trunc[i]), (t, i)
            assert [float(v) for v in o.values()] == [obs[k][i] for k in o], (t, i)
    assert trunc.all()
    # The next step resets every copy (Gymnasium's next-step autoreset).
    obs, rew, term, trunc, _ = vec.step({})
    assert (rew == 0).all() and not term.any() and not trunc.any()
    init = relplan.load(*files).initial_state()
    assert (vec.observation_matrix() == np.array(init)).all()


def test_the_vector_env_checks_its_actions():
    d = CORPUS / "rddl/ippc2011/sysadmin/mdp"
    vec = relplan.make_vec(str(d / "domain.rddl"), str(d / "instance1.rddl"), num_envs=2)
    vec.reset(seed=1)
    with pytest.raises(relplan.InvalidActionError, match="at most 1"):
        vec.step({"reboot___c1": [0, 1], "reboot___c2": [0, 1]})
    # A refused step steps no copy: what follows is what a twin that was
    # never refused does.
    twin = relplan.make_vec(str(d / "domain.rddl"), str(d / "instance1.rddl"), num_envs=2)
    twin.reset(seed=1)
    for _ in range(5):
        a = vec.step({})
        b = twin.step({})
        assert (vec.observation_matrix() == twin.observation_matrix()).all()
        assert (a[1] == b[1]).all()
    with pytest.raises(relplan.InvalidActionError, match="not an action"):
        vec.step({"nope": [1, 1]})
    with pytest.raises(relplan.InvalidActionError, match="expected"):
        vec.step_matrix(np.zeros((3, len(vec.action_keys))))


def test_the_vector_env_steps_a_task_without_actions(tmp_path):
    """No action fluents: every copy still steps (on both threads)."""
    f = tmp_path / "counter.rddl"
    f.write_text(
        """
        domain counter {
            pvariables { x : { state-fluent, int, default = 0 }; };
            cpfs { x' = x + 1; };
            reward = x;
        }
        instance counter1 { domain = counter; horizon = 3; discount = 1.0; }
        """
    )
    vec = relplan.make_vec(str(f), num_envs=130)
    vec.reset(seed=1)
    for t in range(3):
        states, rew, term, trunc = vec.step_matrix(np.zeros((130, 0)))
        assert (rew == t).all(), (t, rew[:3], rew[-3:])
        assert (states[:, 0] == t + 1).all()
    assert trunc.all()


@pytest.mark.parametrize(
    "folder,action",
    [
        ("rddl/ippc2011/sysadmin/mdp", {"reboot___c2": True}),
        ("rddl/ippc2011/elevators/mdp", {"move-current-dir___e0": True}),
        ("rddl-newer/ippc2023/reservoir", {"release___t1": 20.0}),
    ],
    ids=["sysadmin1", "elevators1", "reservoir1"],
)
def test_the_next_state_distribution_is_pyrddlgyms(folder, action):
    """From the initial state under a fixed action, the next state's
    distribution: each fluent's mean over 1,500 draws agrees with
    pyRDDLGym's within 4 standard errors of the difference."""
    d = CORPUS / folder
    theirs, ours = both(d / "domain.rddl", d / "instance1.rddl")
    n = 1500

    def draws(env, seed):
        rows = []
        env.reset(seed=seed)
        for _ in range(n):
            env.reset()
            obs, *_ = env.step(action)
            rows.append([float(v) for v in obs.values()])
        return np.array(rows)

    a, b = draws(ours, 1), draws(theirs, 2)
    assert a.shape == b.shape
    se = np.sqrt(a.var(axis=0, ddof=1) / n + b.var(axis=0, ddof=1) / n)
    diff = np.abs(a.mean(axis=0) - b.mean(axis=0))
    keys = list(ours.observation_space.keys())
    bad = [(keys[j], a[:, j].mean(), b[:, j].mean()) for j in np.flatnonzero(diff > 4 * se + 1e-9)]
    assert not bad, bad
    # Something in it is random (the test would be empty otherwise).
    assert (se > 0).any()
