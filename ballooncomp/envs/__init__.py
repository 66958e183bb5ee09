"""The front ends and what they share: every front end is a view of one
:class:`~ballooncomp.envs.simulator.Simulator` (world + task over a batch), and
:mod:`~ballooncomp.envs.rollout` flies pilots through one."""
