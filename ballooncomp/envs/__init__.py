"""The front ends: thin views of one :class:`~ballooncomp.simulator.Simulator`."""
