"""Comparison of two campaigns' flights (``python -m campaigns.compare REF NEW``).

* :mod:`~campaigns.compare.comparison`: run pairs, metrics, verdict (the library);
* :mod:`~campaigns.compare.align`: track deviations aligned by time and by path progress;
* :mod:`~campaigns.compare.inputs`: reading and pairing the two folders;
* :mod:`~campaigns.compare.tolerances`: the tolerances and their TOML file;
* :mod:`~campaigns.compare.report`: markdown report and overlay figures;
* :mod:`~campaigns.compare.cli`: the command line.
"""
