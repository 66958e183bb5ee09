"""The Gymnasium ids of ballooncomp, registered when ``ballooncomp`` is imported.

Each id makes the single environment (``gymnasium.make``) and the native vector environment
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``) of one scenario; the
episode length is the scenario's (``max_steps``), which ``env.spec.max_episode_steps`` reports.
"""

from __future__ import annotations

import gymnasium

#: Gymnasium id → built-in scenario, one per built-in task
ENV_IDS = {
    "ballooncomp/JDG-v0": "paper",
    "ballooncomp/HWZ-v0": "hwz",
    "ballooncomp/XDT-v0": "xdt",
}
#: any scenario: ``gymnasium.make(GENERIC_ID, scenario=...)``
GENERIC_ID = "ballooncomp/Balloon-v0"


def register_envs() -> None:
    """Register every id (again registering an id already there is skipped)."""
    for env_id, scenario in {**ENV_IDS, GENERIC_ID: "paper"}.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="ballooncomp.envs.single:BalloonEnv",
                vector_entry_point="ballooncomp.envs.vector:BalloonVectorEnv",
                kwargs={"scenario": scenario},
            )


def scenario_of(env_id: str) -> str | None:
    """The scenario a registered ballooncomp id flies, or None for another string."""
    if env_id in gymnasium.registry and env_id.startswith("ballooncomp/"):
        return gymnasium.registry[env_id].kwargs["scenario"]
    return None
