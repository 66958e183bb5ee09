"""The flight and competition viewer: one self-contained HTML page per replay.

:mod:`~ballooncomp.viewer.model` turns flights into the page's data (scenes of balloons, winds,
goals, areas, marks, scoreboards), :mod:`~ballooncomp.viewer.sources` reads them from a run
directory, a competition's output or a scenario flown by a pilot, and
:mod:`~ballooncomp.viewer.page` writes the page with Plotly (the ``[viewer]`` extra) inlined.
"""
