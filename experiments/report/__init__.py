"""The demo's HTML report and the two renderers its figures come from.

- :mod:`~experiments.report.build`: :func:`build_report`, one page from the studies' outputs.
- :mod:`~experiments.report.sections`: one section per study, sentences from its JSON numbers.
- :mod:`~experiments.report.html`: escaping, tables, images, the page and its check scripts.
- :mod:`~experiments.report.view3d`: the interactive 3-D view of a bundle (plotly).
- :mod:`~experiments.report.render`: off-screen PNGs of fields and curves on meshes (matplotlib).
- :mod:`~experiments.report.camera`: the camera angles both renderers share.

The studies import the renderers; the report reads the studies' output files and imports no
study.
"""
