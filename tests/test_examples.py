"""The examples keep their promises: examples/multi_balloon.py's scripted pilots fly to
different results, ranks and points (tests/train/test_multi.py runs the script itself), and
examples/catalogue_mixture.py's task mixes every task that mixes."""

from __future__ import annotations

import runpy
from pathlib import Path

import ballooncomp

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_scripted_pilots_of_multi_balloon_earn_different_marks():
    example = runpy.run_path(str(EXAMPLES / "multi_balloon.py"))  # main() runs only as a script
    env = ballooncomp.make_parallel("paper", num_balloons=8)
    observations, _ = env.reset(seed=0)
    act = example["scripted_pilots"](env)
    step = 0
    while env.agents:
        observations, *_ = env.step(act(observations, step))
        step += 1
    ranking = env.ranking()
    results = [entry["result"] for entry in ranking.values() if entry["result"] is not None]
    assert len(results) >= 5, ranking  # most balloons have a result
    assert max(results) - min(results) > 0.005, ranking  # and they differ
    assert len(results) < 8, ranking  # some land downwind and drift away: no result
    # the four that drift onto the goal reach it at the same distance, 0.02 once measured (their
    # float noise decides nothing): they tie for the win
    assert len({entry["points"] for entry in ranking.values()}) >= 3, ranking
    assert min(entry["rank"] for entry in ranking.values() if entry["rank"]) == 1


def test_the_catalogue_mixture_mixes_every_task_that_mixes(monkeypatch):
    """examples/catalogue_mixture.py's task: every registered task but the sequence and the
    mixture, each a component flown on its own reference fields."""
    import importlib.util

    from ballooncomp.benchmark import protocol
    from ballooncomp.envs.simulator import Simulator
    from ballooncomp.task import registry

    path = EXAMPLES / "catalogue_mixture.py"
    spec = importlib.util.spec_from_file_location("catalogue_mixture", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    registry.task_ids()  # the built-ins scanned, then a copy of the registry to add to
    monkeypatch.setattr(registry.tasks, "entries", dict(registry.tasks.entries))
    example.register()
    mixed = [t for t in registry.task_ids() if t not in ("mixture", "sequence", "catalogue")]
    assert list(protocol.components("catalogue")) == mixed and len(mixed) > 16
    hwz = protocol.condition_scenario("catalogue", "reference", "hwz")
    assert hwz.task.params.tasks[mixed.index("hwz")]["goals"] == [
        list(goal) for goal in protocol.reference_scenario("hwz").task.params.goals
    ]
    sim = Simulator(hwz, 1, 1)
    sim.reset(seed=0)
    assert sim.task.episode_label(0) == "Hesitation Waltz"
