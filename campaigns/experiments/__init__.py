"""Experiments over campaigns, each a command line over ``campaigns.run`` folders.

* :mod:`~campaigns.experiments.guarantee` (over :mod:`~campaigns.experiments.violations`):
  the empirical check of the SMPC's chance constraints;
* :mod:`~campaigns.experiments.compare_guidance` (over
  :mod:`~campaigns.experiments.guidance_comparison`): the paper's guidance against L1 and NPFG;
* :mod:`~campaigns.experiments.compare_controllers`: SMPC against LQMPC on the same draws.
"""
