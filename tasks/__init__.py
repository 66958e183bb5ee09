"""The built-in task plug-ins, installed as ``ballooncomp.tasks``.

They register through the entry-point group ``ballooncomp.tasks`` like any third-party plug-in;
importing this package imports none of them.
"""
