"""A push-recovery atlas: the largest allowable push over models, controllers, push heights, directions and gains.

Each combination is one deterministic largest-push search (:func:`tulip_qp.sweep.largest_impulse`);
the atlas runs them on Dask and keeps a disk cache of finished searches. Modules (one concept each):

- :mod:`~tulip_qp.atlas.grid`: the jobs (:class:`AtlasJob`) and their checks (:func:`build_grid`);
- :mod:`~tulip_qp.atlas.cache`: finished searches on disk, keyed by the settings and the URDF's hash;
- :mod:`~tulip_qp.atlas.run`: the jobs on a Dask cluster, the cache, failures recorded (:func:`run_atlas`);
- :mod:`~tulip_qp.atlas.table`: the tidy table ``atlas.csv`` and the ranking;
- :mod:`~tulip_qp.atlas.bound`: the stored bounds of ``tulip-qp bound`` beside each search (``--bound``);
- :mod:`~tulip_qp.atlas.cli`: the ``tulip-qp atlas`` command.

The figures are in :mod:`tulip_qp.viz.atlas_plots`. Only ``run`` needs Dask (``pip install -e '.[atlas]'``).
"""

from tulip_qp.atlas.grid import AtlasJob, build_grid

__all__ = ["AtlasJob", "build_grid"]
