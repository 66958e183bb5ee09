"""The front ends: thin views of one :class:`~ballooncomp.envs.simulator.Simulator`."""
