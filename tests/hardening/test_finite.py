"""Valid-looking input never yields NaN or nonsense: random valid scenarios flown with random
actions give finite positions, rewards and results, and observations inside their space."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.simulator import Simulator

unit = st.floats(0, 1)
speed = st.floats(0, 1)
direction = st.floats(-1e6, 1e6)
point = st.tuples(unit, unit, unit).map(list)


@st.composite
def winds(draw) -> dict:
    kind = draw(st.sampled_from(["grid", "stations", "layers"]))
    convention = draw(st.sampled_from(["math", "meteorological"]))
    if kind == "grid":
        shape = draw(st.tuples(*(st.integers(1, 3) for _ in range(3))))
        count = shape[0] * shape[1] * shape[2]
        values = [draw(st.lists(g, min_size=count, max_size=count)) for g in (direction, speed)]
        nest = lambda flat: np.array(flat).reshape(shape).tolist()  # noqa: E731
        return {
            "kind": "grid",
            "shape": list(shape),
            "direction_deg": nest(values[0]),
            "speed": nest(values[1]),
            "convention": convention,
            "lookup": draw(st.sampled_from(["nearest", "linear"])),
        }
    count = draw(st.integers(1, 5))
    if kind == "stations":
        return {
            "kind": "stations",
            "positions": draw(st.lists(point, min_size=count, max_size=count)),
            "direction_deg": draw(st.lists(direction, min_size=count, max_size=count)),
            "speed": draw(st.lists(speed, min_size=count, max_size=count)),
            "convention": convention,
            "lookup": draw(st.sampled_from(["nearest", "idw"])),
            "power": draw(st.floats(0.01, 64)),
        }
    altitudes = sorted(set(draw(st.lists(unit, min_size=1, max_size=5))))
    return {
        "kind": "layers",
        "altitudes": altitudes,
        "direction_deg": draw(
            st.lists(direction, min_size=len(altitudes), max_size=len(altitudes))
        ),
        "speed": draw(st.lists(speed, min_size=len(altitudes), max_size=len(altitudes))),
        "convention": convention,
        "lookup": draw(st.sampled_from(["nearest", "linear"])),
    }


@st.composite
def scenarios(draw) -> dict:
    task = draw(
        st.sampled_from(
            [
                {"id": "jdg", "goal": draw(point), "radius": draw(st.floats(1e-6, 2))},
                {
                    "id": "hwz",
                    "goals": draw(st.lists(point, min_size=1, max_size=3)),
                    "radius": draw(st.floats(1e-6, 2)),
                },
                {"id": "xdt", "time_limit": draw(st.integers(1, 30))},
            ]
        )
    )
    data = {
        "max_steps": 30,
        "actions": draw(st.sampled_from([2, 3])),
        "wind": draw(winds()),
        "balloon": {"start": draw(point), "vertical_speed": draw(st.floats(1e-9, 1))},
        "task": task,
    }
    if draw(st.booleans()):
        data["wind_randomization"] = {
            "rotation_deg": draw(st.floats(0, 180)),
            "speed_scale": sorted([draw(st.floats(0, 2)), draw(st.floats(0, 2))]),
            "noise": draw(st.floats(0, 0.2)),
        }
    return data


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=scenarios(),
    seed=st.integers(0, 2**32 - 1),
    actions=st.lists(st.integers(0, 2), min_size=30, max_size=30),
)
def test_random_valid_scenarios_and_actions_stay_finite(data, seed, actions):
    try:
        scenario = ballooncomp.load_scenario(data)
    except ConfigError:
        assume(False)  # not a valid scenario (e.g. the strongest randomised wind above 1)
    sim = Simulator(scenario, 2, 2)
    sim.reset(seed=seed)
    space = sim.observation_space
    for step, action in enumerate(actions):
        chosen = np.full((2, 2), action % scenario.actions)
        outcome = sim.step(chosen)
        assert np.all(np.isfinite(sim.world.coords)), step
        assert np.all(np.isfinite(outcome.reward)), step
        results = sim.results()
        assert not np.any(np.isinf(results)), step  # NaN means "no result"; never infinite
        observation = sim.observe()
        for name, value in observation.items():
            box = space[name]
            assert np.all(np.isfinite(value)), (name, step)
            assert np.all(value >= box.low) and np.all(value <= box.high), (name, step, value)
        if not sim.world.alive.any():
            sim.reset()
