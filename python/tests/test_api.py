"""The checker, the task, the agents and the README's example."""

import os
import pathlib
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import relplan
from conftest import CORPUS, REPO, pyrddlgym


def test_check_reports_a_broken_file_with_its_place(tmp_path):
    bad = tmp_path / "bad.rddl"
    bad.write_text(
        textwrap.dedent(
            """\
            domain d {
                pvariables {
                    p : { state-fluent, bool, default = false };
                };
                cpfs { p' = ~q; };
                reward = 0;
            }
            """
        )
    )
    diags = relplan.check(bad)
    errors = [d for d in diags if d.severity == "error"]
    assert errors, diags
    d = errors[0]
    assert re.fullmatch(r"E\d{4}", d.code)
    assert d.file.endswith("bad.rddl")
    assert (d.line, d.column) == (5, 18), d
    assert "q" in d.message
    assert str(d).startswith(f"{d.file}:5:18: error[{d.code}]")


def test_check_is_clean_on_a_corpus_domain_and_refuses_a_missing_path(corpus):
    d = corpus / "rddl/ippc2011/sysadmin/mdp"
    assert [x for x in relplan.check([d / "domain.rddl", d / "instance1.rddl"]) if x.severity == "error"] == []
    with pytest.raises(OSError):
        relplan.check(corpus / "no-such-file.rddl")


def test_load_gives_the_task(corpus):
    d = corpus / "rddl/ippc2011/sysadmin/mdp"
    t = relplan.load(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    assert t.horizon == 40 and t.max_nondef_actions == 1
    keys = [f["key"] for f in t.state_fluents()]
    assert keys[:2] == ["running___c1", "running___c2"] and len(keys) == 10
    assert {f["range"] for f in t.action_fluents()} == {"bool"}
    import json

    j = json.loads(t.to_json())
    assert j["instance"] == t.instance and len(j["state"]) == 10


def test_load_errors_are_exceptions_with_the_diagnostic(tmp_path):
    bad = tmp_path / "bad.rddl"
    bad.write_text("domain d { pvariables { p : { state-fluent, bool, default = false }; }; cpfs { p' = q; }; reward = 0; }")
    with pytest.raises(relplan.LoadError, match="q"):
        relplan.make(str(bad))


def test_uct_beats_random_on_sysadmin(corpus):
    d = corpus / "rddl/ippc2011/sysadmin/mdp"
    env = relplan.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    uct = relplan.agents.UCT(env, iterations=300, seed=1)
    rnd = relplan.agents.Random(env, seed=1)
    a = uct.evaluate(env, episodes=8, seed=11)
    b = rnd.evaluate(env, episodes=8, seed=11)
    assert a["mean"] > b["mean"] + 2 * (a["std"] + b["std"]) / np.sqrt(8), (a, b)


def test_relplan_agents_act_in_pyrddlgyms_environment(corpus):
    py = pyrddlgym()
    d = corpus / "rddl/ippc2011/sysadmin/mdp"
    theirs = py.make(str(d / "domain.rddl"), str(d / "instance1.rddl"))
    agent = relplan.agents.UCT(theirs, iterations=100, seed=2)
    stats = agent.evaluate(theirs, episodes=2, seed=3)
    assert set(stats) == {"mean", "median", "min", "max", "std"}
    assert stats["mean"] > 0


def test_unknown_planner_is_a_value_error(corpus):
    d = corpus / "rddl/ippc2011/sysadmin/mdp"
    with pytest.raises(ValueError, match="uct"):
        relplan.agents.Agent(str(d / "domain.rddl"), str(d / "instance1.rddl"), planner="nope")
    assert "uct" in relplan.planners()


def test_the_readme_example_runs():
    """The Python example in the README, run as a user would."""
    text = (REPO / "README.md").read_text()
    m = re.search(r"```python\n(.*?)```", text, re.S)
    assert m, "no ```python block in the README"
    out = subprocess.run(
        [sys.executable, "-c", m.group(1)], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip(), "the example prints nothing"


def test_convert_translates_a_ppddl_problem_that_then_runs(corpus, tmp_path):
    d = corpus / "ppddl/ippc2008/ex-blocksworld"
    files = relplan.convert([d / "domain.pddl", d / "p01.pddl"], to="rddl")
    assert len(files) == 2 and all(name.endswith(".rddl") for name in files)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    env = relplan.make(str(tmp_path))
    obs, _ = env.reset(seed=1)
    assert obs and env.horizon
    # Its interm fluents have no PPDDL form: an error that says so.
    with pytest.raises(relplan.LoadError, match="interm"):
        relplan.convert(tmp_path, to="ppddl")
    t = REPO / "domains/triangle-tireworld"
    back = relplan.convert([t / "domain.rddl", t / "instance1.rddl"], to="ppddl")
    (name, text), = back.items()
    assert name.endswith(".ppddl") and "(define" in text
    with pytest.raises(ValueError):
        relplan.convert(tmp_path, to="xml")


def test_record_then_learn_with_both_learners(tmp_path):
    """Experiences recorded on the bundled Triangle Tireworld, then learned
    into rules (pasula) and into an RDDL domain (lfit) that checks clean."""
    exp = tmp_path / "exp.jsonl"
    n = relplan.record(str(REPO / "domains/triangle-tireworld"), "triangle_tireworld_1", path=exp, steps=300, seed=1)
    assert n == 300 and len(exp.read_text().splitlines()) == 300
    rules = relplan.learn(exp, learner="pasula")
    assert "ACTION" in rules or "action" in rules.lower()
    domain = REPO / "domains/triangle-tireworld/domain.rddl"
    text = relplan.learn(exp, learner="lfit", skeleton=domain)
    out = tmp_path / "learned.rddl"
    out.write_text(text)
    inst = REPO / "domains/triangle-tireworld/instance1.rddl"
    assert [d for d in relplan.check([out, inst]) if d.severity == "error"] == []
    with pytest.raises(ValueError, match="skeleton"):
        relplan.learn(exp, learner="lfit")
    with pytest.raises(ValueError, match="policy"):
        relplan.record(str(REPO / "domains/triangle-tireworld"), "triangle_tireworld_1", path=exp, policy="nope")


def test_errors_are_relplans_exceptions():
    for e in (relplan.LoadError, relplan.InvalidActionError, relplan.PreconditionError, relplan.EpisodeEndedError):
        assert issubclass(e, relplan.RelplanError) and issubclass(e, Exception)
        assert e.__module__ == "relplan", e.__module__
