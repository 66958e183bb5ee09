"""Presets: PPO's settings and the mastery test they bring, and what a config keeps its own."""

from __future__ import annotations

from pathlib import Path

import pytest

from ballooncomp.core.errors import ConfigError
from ballooncomp.train import config as configs
from ballooncomp.train.config import PRESETS, CurriculumConfig, TrainConfig, load_train_config
from ballooncomp.train.runner import TaskRecord, Trial, TrialState

MasteryTest = configs.TestConfig  # a name pytest does not take for a test class


def test_the_fast_preset_judges_mastery_greedily():
    config = TrainConfig(preset="fast")
    assert config.curriculum.test == MasteryTest(**PRESETS["fast"].test)
    assert config.curriculum.test.greedy
    assert config.resolved_ppo().learning_rate == PRESETS["fast"].ppo["learning_rate"]


def test_the_paper_preset_keeps_the_papers_test():
    assert TrainConfig(preset="paper").curriculum.test == MasteryTest()
    assert TrainConfig().curriculum.test == MasteryTest()


def test_a_configs_test_fields_go_over_the_presets():
    # As `ppo` over the preset's PPO: the fields given change, the others stay the preset's.
    config = load_train_config(None, preset="fast", **{"curriculum.test.greedy": False})
    assert config.curriculum.test == MasteryTest(greedy=False, envs=10, episodes=10)
    config = load_train_config(None, preset="fast", **{"curriculum.test.episodes": 20})
    assert config.curriculum.test == MasteryTest(greedy=True, envs=10, episodes=20)
    # Steps without episodes: a test of that many steps (greedy, in the preset's 10 envs).
    config = load_train_config(None, preset="fast", **{"curriculum.test.steps": 400})
    assert config.curriculum.test == MasteryTest(greedy=True, envs=10, steps=400)
    given = CurriculumConfig(schedule="two_steps", test=MasteryTest(steps=400))
    assert TrainConfig(preset="fast", curriculum=given).curriculum.test == MasteryTest(
        greedy=True, envs=10, steps=400
    )
    # The paper's preset has no test of its own: the given fields over the paper's test.
    config = load_train_config(None, preset="paper", **{"curriculum.test.greedy": True})
    assert config.curriculum.test == MasteryTest(greedy=True)


def test_a_curriculum_without_a_test_gets_the_presets():
    config = TrainConfig(preset="fast", curriculum=CurriculumConfig(schedule="two_steps"))
    assert config.curriculum.schedule == "two_steps"
    assert config.curriculum.test == MasteryTest(**PRESETS["fast"].test)


def test_a_config_as_run_reads_back_as_the_same_run():
    config = TrainConfig(preset="fast", curriculum={"schedule": "linear"})
    again = load_train_config(config.as_run())
    assert again.as_run() == config.as_run()


def _summary_with(tmp_path, preset: str, final: dict) -> object:
    trial = Trial(TrainConfig(preset=preset, curriculum={"schedule": "from_scratch"}), tmp_path)
    trial.state = TrialState(phase="done", tasks=[TaskRecord(1, 0.025)], final=final)
    return trial._summary()


def test_solved_is_judged_by_the_policy_that_judged_mastery(tmp_path):
    # The sampling policy lands 9 times in 10, the greedy one never: the paper's protocol
    # (a sampling test) calls that solved, a greedy test does not; and the other way round.
    sampling_lands = {"reward": 0.9, "success": 0.9, "greedy_reward": 0.0, "greedy_success": 0.0}
    greedy_lands = {"reward": 0.2, "success": 0.2, "greedy_reward": 1.0, "greedy_success": 1.0}
    assert _summary_with(tmp_path, "paper", sampling_lands).solved
    assert not _summary_with(tmp_path, "fast", sampling_lands).solved
    assert not _summary_with(tmp_path, "paper", greedy_lands).solved
    assert _summary_with(tmp_path, "fast", greedy_lands).solved


def test_a_task_moves_on_after_its_step_budget(tmp_path):
    config = TrainConfig(
        preset="paper",
        ppo={"steps_per_iteration": 200, "epochs": 1},
        curriculum={
            "schedule": "custom",
            "values": [0.25, 0.125],
            "threshold": 1.0,  # never mastered: only the budgets end a task
            "max_iterations": 50,
            "max_steps": 500,
            "test": {"steps": 200, "envs": 5},
        },
    )
    summary = Trial(config, tmp_path / "run").run()
    # 500 steps in 200-step iterations: the third iteration passes the budget.
    assert [task.iterations for task in summary.task_list] == [3, 3]
    assert summary.training_steps == 1200


def test_the_exploring_experiment_trains_the_final_task_alone_with_a_bonus():
    from ballooncomp.train.sweep import TrialJob

    config = TrialJob("fast", "from_scratch_explore", 0, 7, "out").config()
    assert config.curriculum.schedule == "from_scratch"
    assert config.curriculum.max_steps == 300_000
    assert config.exploration.kind == "count" and config.seed == 7
    assert config.curriculum.test.greedy  # the preset's test: the experiment sets none


@pytest.mark.parametrize(
    "path",
    sorted((Path(__file__).parents[2] / "examples" / "train").glob("*.yaml")),
    ids=lambda path: path.name,
)
def test_every_example_training_config_loads(path):
    config = load_train_config(path)
    assert config.as_run()["ppo"]  # resolved: scenario, curriculum and preset all valid


def test_steps_the_fast_presets_environments_do_not_divide_are_refused_with_the_nearest():
    # The fast preset collects from 8 environments: a user's 300-step iteration is refused,
    # naming the field, the value and the multiples on either side.
    with pytest.raises(ConfigError) as refused:
        load_train_config(None, preset="fast", **{"ppo.steps_per_iteration": 300})
    message = str(refused.value)
    assert "ppo.steps_per_iteration: 300 is not a multiple of num_envs 8" in message
    assert "e.g. 296 or 304" in message
    with pytest.raises(ConfigError, match=r"num_envs × balloons = 24: use a multiple, e\.g\. 24$"):
        load_train_config(None, preset="fast", balloons=3, **{"ppo.steps_per_iteration": 16})
