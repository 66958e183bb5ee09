"""Eight balloons fly the Judge Declared Goal task together and are ranked as in a competition.

    python examples/multi_balloon.py                    # scripted pilots, figure in multi_balloon.png
    python examples/multi_balloon.py --run runs/fast    # the last agent of a training run instead

Each scripted pilot climbs for a number of steps of its own, drifts with the upper wind, and
descends when the descent would end near the goal: different climbs, different marks.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import ballooncomp
from ballooncomp.envs.parallel import BalloonParallelEnv


def scripted_pilots(env: BalloonParallelEnv):
    """Pilot i climbs 10 + 2·i steps, holds its altitude by climbing and sinking in turn while
    the upper wind carries it west, and sinks to land once past the goal by a margin."""
    climbs = {agent: 10 + 2 * number for number, agent in enumerate(env.possible_agents)}
    goal_x = env.sim.task.drawing().goals[0, 0]

    def act(observations: dict, step: int) -> dict:
        actions = {}
        for agent, observation in observations.items():
            x = observation["position"][0]
            if step < climbs[agent]:
                actions[agent] = 1
            elif x > goal_x - 0.05:  # not yet past the goal: hover in the upper wind
                actions[agent] = step % 2
            else:
                actions[agent] = 0
        return actions

    return act


def trained_pilots(run: Path):
    from ballooncomp.train.evaluate import load_policy

    policy, _ = load_policy(run)
    rng = np.random.default_rng(0)

    def act(observations: dict, step: int) -> dict:
        agents = list(observations)
        # Each observation is a dict of 1-D entries: concatenated, the vector the agent learned on.
        flat = np.stack([np.concatenate(list(observations[a].values())) for a in agents])
        return dict(zip(agents, policy.act(flat, rng).tolist(), strict=True))

    return act


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--run", type=Path, help="a training run whose last agent flies all balloons"
    )
    parser.add_argument("--out", type=Path, default=Path("multi_balloon.png"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    env = ballooncomp.make_parallel("paper", num_balloons=8)
    observations, infos = env.reset(seed=args.seed)
    paths = {agent: [info["position"]] for agent, info in infos.items()}
    act = trained_pilots(args.run) if args.run else scripted_pilots(env)
    step = 0
    while env.agents:
        observations, _, _, _, infos = env.step(act(observations, step))
        for agent, info in infos.items():
            paths[agent].append(info["position"])
        step += 1
    print(f"{'balloon':<12} {'result':>8} {'rank':>5} {'points':>7}")
    for agent, entry in sorted(
        env.ranking().items(), key=lambda item: (item[1]["rank"] or 99, item[0])
    ):
        result = "no result" if entry["result"] is None else f"{entry['result']:.3f}"
        print(f"{agent:<12} {result:>8} {entry['rank'] or '-':>5} {entry['points']:>7}")
    from ballooncomp.envs.render import figure_of

    figure = figure_of(env.sim, dpi=110)
    figure.draw([np.array(path) for path in paths.values()], labels=list(paths))
    figure.save(str(args.out))
    print(f"figure of all trajectories: {args.out}")


if __name__ == "__main__":
    main()
