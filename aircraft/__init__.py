"""The MH850 flying wing in JSBSim: plant, trim, linear models, battery and wind.

This package is the only place that knows JSBSim property paths and imperial units;
everything it exposes is SI.
"""
