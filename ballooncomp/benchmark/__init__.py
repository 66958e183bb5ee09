"""The benchmark: every registered task, learned and flown by each algorithm under one protocol,
scored on one task-neutral scale where 0 is the random pilot and 1 the planner
(:mod:`~ballooncomp.benchmark.protocol`); the algorithms behind a small interface
(:mod:`~ballooncomp.benchmark.algorithms`); the suite that runs them, resumably
(:mod:`~ballooncomp.benchmark.suite`), and its table and figure
(:mod:`~ballooncomp.benchmark.table`). ``ballooncomp benchmark`` is its command."""
