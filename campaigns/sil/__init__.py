"""The software-in-the-loop flight of one run.

* :mod:`~campaigns.sil.loop`: plant, guidance, heading loop and autopilot, multi-rate;
* :mod:`~campaigns.sil.flight_log`: the 10 Hz log's columns and its CSV;
* :mod:`~campaigns.sil.loop_steps`: how each loop step was served (hard QP, soft, feedback);
* :mod:`~campaigns.sil.flight_modes`: the flight modes a ground station commands.
"""
