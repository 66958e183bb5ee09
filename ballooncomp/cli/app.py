"""The `ballooncomp` command line. It parses, calls the library, and prints: no logic here."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape

from ballooncomp.cli.bench import bench_app
from ballooncomp.cli.benchmark import benchmark_command
from ballooncomp.cli.common import (
    MARKUP,
    Address,
    Backend,
    Settings,
    comma_names,
    console,
    err,
    fail,
    parse_settings,
    print_table,
    progress_line,
    seed_option,
    user_errors,
)
from ballooncomp.cli.compete import compete_command
from ballooncomp.cli.new_task import new_task_command
from ballooncomp.cli.score import score_command
from ballooncomp.cli.viewer import replay_command, serve_command
from ballooncomp.cli.wind import wind_app
from ballooncomp.task import registry
from ballooncomp.train.schedules import ALONG_PLAN, CURRICULA, listed

if TYPE_CHECKING:  # imported where used: the command line starts without them
    from ballooncomp.pilots.episodes import PilotReport
    from ballooncomp.scenario import Scenario

app = typer.Typer(
    help="Hot-air-balloon competition tasks as reinforcement-learning problems.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=MARKUP,
)
app.add_typer(bench_app, name="bench")
app.add_typer(wind_app, name="wind")
app.command("compete")(compete_command)
app.command("score")(score_command)
app.command("benchmark")(benchmark_command)
app.command("replay")(replay_command)
app.command("serve")(serve_command)
app.command("new-task")(new_task_command)


def _print_version(value: bool) -> None:
    if value:
        from ballooncomp.core.version import package_version

        typer.echo(f"ballooncomp {package_version()}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    pass  # the options above act as they are parsed


@app.command("tasks")
@user_errors
def tasks_command(
    markdown: Annotated[
        bool,
        typer.Option(
            "--markdown", help="Print the catalogue page (docs/tasks/index.md) as Markdown."
        ),
    ] = False,
    as_json: Annotated[
        bool,
        typer.Option(
            "--json",
            help="Print every task as JSON: id, name, Gymnasium id, result, better, actions, "
            "observation entries, parameters and source (a task that fails to load: its error).",
        ),
    ] = False,
) -> None:
    """List the registered competition tasks (built-in and plug-ins), their Gymnasium ids and
    where they come from. Piped, the rows are plain text, every cell whole."""
    if markdown:
        from ballooncomp.report.catalogue import catalogue_markdown

        typer.echo(catalogue_markdown(), nl=False)
        return
    if as_json:
        typer.echo(json.dumps(_task_records(), indent=2, ensure_ascii=False))
        return
    from ballooncomp.envs.registration import env_id

    rows, failed = [], []
    for task_id, (target, source) in registry.task_sources().items():
        where = f"{source} ({target})"
        try:
            task = registry.get_task(task_id)
        except registry.TaskLoadError as error:
            failed.append(len(rows))
            rows.append(
                [task_id, "", "failed to load", "", "", str(error.__cause__ or error), where]
            )
            continue
        params = ", ".join(task.Config.model_fields)
        actions = "-" if task.task_actions == 1 else "yes"
        rows.append([task_id, env_id(task_id), task.name, task.better, actions, params, where])
    columns = ["id", "Gymnasium id", "task", "better", "task action", "parameters", "source"]
    print_table("ballooncomp tasks", columns, rows, failed=failed)


def _task_records() -> list[dict[str, Any]]:
    from ballooncomp.report.catalogue import describe

    records = []
    for task_id, (target, source) in registry.task_sources().items():
        try:
            registry.get_task(task_id)  # a plug-in that fails to load: its error, not a scenario's
            record = describe(task_id)
        except registry.TaskLoadError as error:
            record = {"id": task_id, "error": str(error.__cause__ or error)}
        records.append({**record, "source": source, "entry_point": target})
    return records


@app.command("fly")
@user_errors
def fly_command(
    scenario: Annotated[
        str, typer.Argument(help="A built-in scenario (paper, hwz, xdt) or a YAML/TOML/JSON file.")
    ] = "paper",
    pilot: Annotated[
        str,
        typer.Option(
            "--pilot",
            "--policy",
            help="planner: a planned flight (the shortest successful one where exhaustive search "
            "applies, else the best a search finds; on the briefing where the wind flown is "
            "drawn); random: seeded random actions; hover; climb-then-descend; mpc: replans on "
            "the briefing corrected by the wind felt (at most every 10 steps; mpc-every-step: "
            "at every step it felt news); oracle: plans on the wind flown.",
        ),
    ] = "planner",
    seed: Annotated[int, seed_option("Seed for the environment and the random pilot.")] = 0,
    output: Annotated[
        Path, typer.Option("--out", help="Where to write the figure of the flight (PNG).")
    ] = Path("flight.png"),
    settings: Settings = [],  # noqa: B006 - typer needs a literal default
) -> None:
    """Fly a scenario with a scripted pilot and draw the flight (3-D, x–y and x–z panels)."""
    from ballooncomp.core.files import output_path
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.pilots.scripted import PlanPilot
    from ballooncomp.report.flights import draw_flights, fly_one
    from ballooncomp.scenario import load_scenario

    loaded = load_scenario(scenario, **parse_settings(settings))
    output = output_path(output, ".png")
    chosen = make_pilot(pilot, loaded)
    if isinstance(chosen, PlanPilot):
        console.print(f"planner: a planned flight of {chosen.steps} steps")
    flight = fly_one(loaded, chosen, seed)
    path = draw_flights(loaded, [flight], output)
    result = loaded.result_text(flight.result)
    success = "success" if flight.success else "no success"
    console.print(
        f"{loaded.name}: {flight.steps} steps, {flight.outcome}, {success}, reward "
        f"{flight.reward:g}, result {result}; figure written to {path}",
        highlight=False,
    )
    site = loaded.build_site()
    if site is not None:
        console.print(
            f"  {site.name or 'site'}: {flight.steps * site.step_s / 60:.0f} min; launched at "
            f"{site.position_text(flight.positions[0])}; ended at "
            f"{site.position_text(flight.positions[-1])}",
            highlight=False,
        )


Curriculum = Annotated[
    str | None,
    typer.Option(
        help=f"{listed([*CURRICULA, 'custom', ALONG_PLAN])}: {ALONG_PLAN} starts along the "
        "planner's flight (default: the config's, else fast)."
    ),
]


@app.command("train")
@user_errors
def train_command(
    config: Annotated[
        Path | None,
        typer.Argument(help="A training config (YAML/TOML/JSON), e.g. examples/train/fast.yaml."),
    ] = None,
    curriculum: Curriculum = None,
    preset: Annotated[
        str | None,
        typer.Option(
            help="PPO preset: paper (the paper's protocol exactly, docs/paper.md) or fast (ours)."
        ),
    ] = None,
    seed: Annotated[int | None, seed_option("Seed of everything random in the trial.")] = None,
    scenario: Annotated[
        str | None, typer.Option(help="The final task's scenario: a built-in name or a file.")
    ] = None,
    out: Annotated[Path, typer.Option(help="The run directory to write.")] = Path("runs/trial"),
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted run in --out.")
    ] = False,
    device: Annotated[str | None, typer.Option(help="torch device: cpu (default) or cuda.")] = None,
    balloons: Annotated[
        int | None,
        typer.Option(min=1, help="Balloons per environment, one shared policy (default 1)."),
    ] = None,
    tensorboard: Annotated[
        Path | None,
        typer.Option(help="Also log TensorBoard scalars here (needs the \\[tensorboard] extra)."),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    figure: Annotated[
        bool,
        typer.Option(
            help="Write RUN/flight.png: the final agent's greedy flight beside the planner's."
        ),
    ] = True,
    settings: Annotated[
        list[str],
        typer.Option(
            "--set",
            help="Override a training field, KEY=VALUE, e.g. --set ppo.learning_rate=0.001.",
        ),
    ] = [],  # noqa: B006
) -> None:
    """Train one trial: PPO on a curriculum of tasks, written to a run directory.

    Ends with the final agent's success, sampling and greedy, and (unless --no-figure) a
    figure of its greedy flight beside the planner's shortest one."""
    from ballooncomp.train import rundir
    from ballooncomp.train.config import load_train_config
    from ballooncomp.train.runner import Trial

    overrides = {
        "curriculum.schedule": curriculum,
        "preset": preset,
        "seed": seed,
        "scenario": scenario,
        "device": device,
        "balloons": balloons,
        **parse_settings(settings),
    }
    # Resuming without a config file takes the run's own (the trial refuses changes), read
    # inside the run; resuming a folder that holds no run is refused rather than started afresh
    # (but one a trial was killed in as it began is begun again).
    if resume:
        trial = Trial.resuming(out, config, overrides, tensorboard=tensorboard)
    else:
        trial = Trial(load_train_config(config, **overrides), out, tensorboard=tensorboard)
    summary = run_with_progress(trial, resume, quiet)
    print_summary(trial.config, summary, out)
    if figure:
        from ballooncomp.report.flights import learned_and_planned

        path = learned_and_planned(trial, out / rundir.FLIGHT)
        console.print(f"its flight beside the planner's: {path}", highlight=False)


def print_summary(config: Any, summary: Any, run: Path) -> None:
    solved = "solved" if summary.solved else "not solved"
    console.print(
        f"{config.curriculum.schedule} curriculum, {config.preset} preset, seed {config.seed}: "
        f"{summary.training_steps:,} training steps, {summary.tasks} tasks; final success "
        f"{summary.final_success:.3f} stochastic, {summary.final_greedy_success:.3f} greedy; "
        f"{solved}, {summary.wall_seconds:.1f} s; run directory {run}",
        highlight=False,
    )


def run_with_progress(trial: Any, resume: bool, quiet: bool) -> dict[str, Any]:
    """Run a trial with a rich progress line: task, iteration, latest test reward, steps."""
    with progress_line("training", quiet=quiet) as update:

        def show(event: dict[str, Any]) -> None:
            tasks = event["tasks"]
            update(
                total=tasks,
                completed=event["task"] - 1,
                description=f"task {event['task']}" + (f"/{tasks}" if tasks else ""),
                detail=f"{event['phase']} · iteration {event['iteration']} · test reward "
                f"{event['test_success']:.2f} · {event['total_steps']:,} steps",
            )

        if not quiet:
            trial.progress = show
        return trial.run(resume=resume)


@app.command("eval")
@user_errors
def eval_command(
    run: Annotated[
        Path | None,
        typer.Argument(help="A run directory made by `ballooncomp train` (or give --pilot)."),
    ] = None,
    pilot: Annotated[
        str | None,
        typer.Option(
            help="Instead of an agent, fly this pilot over --episodes episodes of --scenario: "
            "planner (open loop on the briefing), mpc, mpc-every-step, oracle, random, hover, "
            "climb-then-descend."
        ),
    ] = None,
    vertical_speed: Annotated[
        float | None, typer.Option(help="Test on the run's scenario with this vertical speed.")
    ] = None,
    scenario: Annotated[
        str | None, typer.Option(help="Test on this scenario (a file or built-in name) instead.")
    ] = None,
    version: Annotated[
        int | None,
        typer.Option(min=1, help="Agent version (the best model of that task; default: the last)."),
    ] = None,
    episodes: Annotated[
        int | None, typer.Option(min=1, help="Test this many episodes instead of 5000 steps.")
    ] = None,
    greedy: Annotated[
        bool,
        typer.Option("--greedy", help="Only the greedy test (most likely action), not both."),
    ] = False,
    seed: Annotated[int, seed_option("Seed of the test environments.")] = 0,
    balloons: Annotated[
        int | None,
        typer.Option(
            min=1, help="Also fly this many balloons together and rank them (default: the run's)."
        ),
    ] = None,
    held_out: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Instead: N held-out episodes of a scenario that draws them (goals, speeds), "
            "drawn from --held-out-seed on, that the planner can fly; the agent against the "
            "planner and the random pilot.",
        ),
    ] = None,
    held_out_seed: Annotated[
        int, seed_option("The first seed held-out episodes are drawn with.")
    ] = 1000,
    as_pilots: Annotated[
        bool,
        typer.Option(
            "--as-pilots",
            help="Fly the agent greedily as --pilot flies a pilot: --episodes episodes of "
            "--scenario (default 100 of the run's), episode i in its own environment seeded "
            "--seed + i, so it meets the very episodes (the same drawn truths) the pilots do.",
        ),
    ] = False,
) -> None:
    """Test an agent of a run, stochastically and greedily: the paper's test (5000 steps), or a
    number of episodes; for a multi-balloon run also the rank and points distribution of its
    balloons flying together; or on held-out episodes of a goal-conditioned task."""

    from ballooncomp.train.evaluate import evaluate_run

    if as_pilots:
        if run is None or pilot is not None:
            fail("--as-pilots flies a run's agent: give a run directory, not --pilot")
        ignored = given(
            ("--vertical-speed", vertical_speed),
            ("--greedy", greedy or None),
            ("--balloons", balloons),
            ("--held-out", held_out),
        )
        if ignored:
            fail(f"--as-pilots flies one balloon greedily; drop {', '.join(ignored)}")
        print_agent_as_pilot(run, version, scenario, episodes, seed)
        return
    if pilot is not None:
        if run is not None:
            fail("give a run directory or --pilot, not both")
        ignored = given(
            ("--vertical-speed", vertical_speed),
            ("--version", version),
            ("--greedy", greedy or None),
            ("--balloons", balloons),
            ("--held-out", held_out),
        )
        if ignored:
            fail(
                f"--pilot flies the scenario as it is, an agent's options aside; drop {', '.join(ignored)}"
            )
        print_pilot(pilot, scenario, episodes, seed)
        return
    if run is None:
        fail("give a run directory to test its agent, or --pilot NAME --scenario FILE")
    if vertical_speed is not None and scenario is not None:
        fail("give --vertical-speed or --scenario, not both")
    if held_out is not None:
        ignored = given(
            ("--vertical-speed", vertical_speed),
            ("--episodes", episodes),
            ("--balloons", balloons),
            ("--greedy", greedy or None),
        )
        if ignored:
            fail(f"--held-out flies each held-out episode its own way; drop {', '.join(ignored)}")
        print_held_out(run, version, scenario, held_out, held_out_seed, seed)
        return
    report = evaluate_run(
        run,
        version=version,
        scenario=scenario,
        vertical_speed=vertical_speed,
        episodes=episodes,
        greedy=greedy,
        seed=seed,
        balloons=balloons,
    )
    for mode in ("stochastic", "greedy"):
        result = report.get(mode)
        if result is None:
            continue
        console.print(
            f"agent version {report['version']} on {report['scenario']} ({mode}): success rate "
            f"{result.success:.3f} ({result.successes} of {result.episodes} episodes), test reward "
            f"{result.reward:.3f}; episode length mean {result.mean_length:.1f}, min "
            f"{result.min_length}, max {result.max_length}; median result "
            f"{report['target'].result_text(result.median_result)}",
            highlight=False,
        )
    competition = report.get("competition")
    if competition is not None:
        ranks = ", ".join(
            f"{'no result' if r == 0 else f'rank {r}'}: {n}"
            for r, n in competition.rank_counts.items()
        )
        console.print(
            f"{competition.balloons} balloons together, {competition.episodes} episodes: success rate "
            f"{competition.success_rate:.3f}; points mean {competition.mean_points:.0f}, median "
            f"{competition.median_points:.0f}; ranks {ranks}",
            highlight=False,
        )


def print_pilot(pilot: str, scenario: str | None, episodes: int | None, seed: int) -> None:
    """``eval --pilot``: the pilot's success over drawn episodes, episode i seeded seed + i."""
    from ballooncomp.pilots.episodes import fly_pilot
    from ballooncomp.scenario import load_scenario

    if scenario is None:
        fail("--pilot flies a scenario: give --scenario FILE (or a built-in name)")
    count = 100 if episodes is None else episodes
    target = load_scenario(scenario)
    with progress_line(f"flying {pilot}", count, counted=True) as update:
        report = fly_pilot(target, pilot, count, seed, lambda n: update(advance=n))
    print_report(f"pilot {pilot}", target, report, seed)


def print_agent_as_pilot(
    run: Path, version: int | None, scenario: str | None, episodes: int | None, seed: int
) -> None:
    """``eval RUN --as-pilots``: the agent, greedy, over the episodes ``eval --pilot`` flies."""
    from ballooncomp.pilots.episodes import fly_pilot
    from ballooncomp.scenario import load_scenario
    from ballooncomp.train.acting import AgentPilot
    from ballooncomp.train.config import run_config
    from ballooncomp.train.evaluate import agent_fleet, check_fits, load_policy

    policy, checkpoint = load_policy(run, version)
    target = load_scenario(scenario if scenario is not None else run_config(run).scenario)
    fleet = agent_fleet(checkpoint)  # one balloon, or the fleet it learned to observe
    check_fits(target, checkpoint, fleet.balloons)
    count = 100 if episodes is None else episodes
    name = f"agent version {checkpoint['task']} of {run}"
    with progress_line("flying the agent", count, counted=True) as update:
        report = fly_pilot(
            target,
            lambda _: AgentPilot(policy, greedy=True),
            count,
            seed,
            lambda n: update(advance=n),
            name=name,
            fleet=fleet,
        )
    print_report(f"{name} (greedy)", target, report, seed)


def given(*options: tuple[str, object]) -> list[str]:
    """The flags of ``(flag, value)`` pairs whose value was given (not None)."""
    return [flag for flag, value in options if value is not None]


def print_report(who: str, target: Scenario, report: PilotReport, seed: int) -> None:
    """One line of a pilot's (or an agent's) flights: episode i seeded ``seed + i``."""
    flown = f"{report.episodes} episodes"
    if report.balloons > 1:
        flown = f"{report.episodes} flights: {report.worlds} episodes × {report.balloons} balloons"
    console.print(
        f"{who} on {target.name}: success rate {report.success:.3f} ({report.successes} of "
        f"{flown}, seeds {seed} to {seed + report.worlds - 1}); episode "
        f"length mean {report.mean_length:.1f}; median result "
        f"{target.result_text(report.median_result)}",
        highlight=False,
    )


def print_held_out(
    run: Path, version: int | None, scenario: str | None, count: int, first: int, seed: int
) -> None:
    from ballooncomp.scenario import load_scenario
    from ballooncomp.train.config import run_config
    from ballooncomp.train.evaluate import check_fits, load_policy
    from ballooncomp.train.held_out import fly_held_out, held_out_episodes

    policy, checkpoint = load_policy(run, version)
    target = load_scenario(scenario if scenario is not None else run_config(run).scenario)
    check_fits(target, checkpoint)
    with err.status(f"drawing {count} held-out episodes the planner can fly"):
        episodes = held_out_episodes(target, count, first)
    with err.status(f"flying {count} held-out episodes"):
        report = fly_held_out(policy, episodes, seed=seed)

    def line(figures: dict) -> str:
        ratio = figures["greedy_flight_over_plan"]
        return (
            f"greedy success {figures['greedy_success']:.3f}, sampling "
            f"{figures['sampling_success']:.3f}, random pilot {figures['random_success']:.3f}, "
            "planner 1.000; greedy flights "
            + ("none landed" if ratio is None else f"{ratio:.2f}× the planner's (median)")
        )

    figures = report.summary()
    console.print(
        f"agent version {checkpoint['task']} on {count} held-out episodes of {target.name} "
        f"(seeds {first}–{figures['seeds'][-1]}, the planner flies each): {line(figures)}",
        highlight=False,
    )
    labels = report.labels()
    for label in labels if len(labels) > 1 else []:
        mine = report.summary(label)
        console.print(f"  {label} ({mine['episodes']} episodes): {line(mine)}", highlight=False)


@app.command("render")
@user_errors
def render_command(
    run: Annotated[Path, typer.Argument(help="A run directory made by `ballooncomp train`.")],
    version: Annotated[
        list[int] | None,
        typer.Option(
            min=1,
            help="Agent version(s) to fly (repeatable; default: up to four across the curriculum).",
        ),
    ] = None,
    output: Annotated[
        Path,
        typer.Option(
            "--out",
            help="PNG (x–z flights, as the paper's Figure 4) or MP4 (a flight in three panels, \\[video] extra).",
        ),
    ] = Path("flights.png"),
    attempts: Annotated[
        int, typer.Option(min=1, help="Episodes to try for a successful flight.")
    ] = 50,
    seed: Annotated[int, seed_option("Seed of the flights.")] = 0,
) -> None:
    """Draw flights of a run's agents on their tasks: each version flies its own task."""
    from ballooncomp.report.flights import render_run

    path = render_run(run, versions=version, path=output, attempts=attempts, seed=seed)
    console.print(f"written to {path}")


@app.command("reproduce")
@user_errors
def reproduce_command(
    out: Annotated[
        Path, typer.Option(help="The reproduction directory (one run directory per trial).")
    ] = Path("runs/reproduction"),
    # Unset options are None: --resume takes them from the reproduction, and refuses changes.
    trials: Annotated[
        int | None, typer.Option(min=1, help="Trials per experiment (default 10).")
    ] = None,
    experiments: Annotated[
        str | None,
        typer.Option(
            help="Comma-separated experiments (default: every one: fast, slow, linear, "
            "two_steps, from_scratch, adaptive, from_scratch_explore)."
        ),
    ] = None,
    preset: Annotated[
        list[str] | None,
        typer.Option(help="PPO preset(s): paper, fast (repeatable; default paper)."),
    ] = None,
    seed: Annotated[int | None, seed_option("Trial NN uses seed + NN (default 0).")] = None,
    jobs: Annotated[
        int | None, typer.Option(min=1, help="Trials side by side (default: the number of cores).")
    ] = None,
    backend: Backend = "local",
    address: Address = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted reproduction in --out.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    settings: Annotated[
        list[str],
        typer.Option("--set", help="Override a training field in every trial, KEY=VALUE."),
    ] = [],  # noqa: B006
) -> None:
    """Run the paper's experiments: every curriculum, several trials each, in parallel."""
    import time

    from ballooncomp.train.sweep import reproduce

    chosen = comma_names(experiments)
    started = time.perf_counter()
    run = functools.partial(
        reproduce,
        out,
        presets=tuple(preset) if preset else None,
        experiments=chosen,
        trials=trials,
        seed=seed,
        jobs=jobs,
        backend=backend,
        address=address,
        resume=resume,
        overrides=parse_settings(settings) or None,
    )
    with progress_line("trials", counted=True, quiet=quiet) as update:

        def show(counts: dict[str, int]) -> None:
            update(
                total=counts["total"],
                completed=counts["done"],
                detail=f"{counts['running']} running, {counts['left']} left",
            )

        summaries = run() if quiet else run(progress=show)
    console.print(
        f"{len(summaries)} trials in {out} ({time.perf_counter() - started:.0f} s); "
        f"write the report with: ballooncomp report {out}",
        highlight=False,
    )


@app.command("report")
@user_errors
def report_command(
    reproduction: Annotated[
        Path, typer.Argument(help="A reproduction directory made by `ballooncomp reproduce`.")
    ],
    out: Annotated[
        Path | None, typer.Option(help="Where to write the report (default: DIR/report).")
    ] = None,
    trials_for_figures: Annotated[
        list[int] | None,
        typer.Option(
            min=0,
            help="Trial number(s) the figures use (repeatable; default: all). Table 1 uses every trial.",
        ),
    ] = None,
    test_steps: Annotated[
        int, typer.Option(min=1, help="Figure 5: test steps per agent version and task.")
    ] = 5000,
    test_envs: Annotated[
        int, typer.Option(min=1, help="Figure 5: test environments side by side.")
    ] = 25,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress line.")] = False,
) -> None:
    """Table 1 and Figures 1–6 of the paper from a reproduction's run directories."""
    from ballooncomp.report.reproduction import HeatmapBudget, write_report

    budget = HeatmapBudget(steps=test_steps, envs=test_envs)
    run = functools.partial(
        write_report, reproduction, out, figure_trials=trials_for_figures, budget=budget
    )
    if quiet:
        report = run()
    else:
        with err.status("report") as status:
            report = run(progress=lambda what: status.update(escape(what)))
    console.print(escape(report.summary()), highlight=False)


if __name__ == "__main__":
    app()
