"""Software-in-the-loop flights and Monte Carlo campaigns of the MH850 with the SMPC autopilot."""
