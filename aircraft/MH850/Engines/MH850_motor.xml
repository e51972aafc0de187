<?xml version="1.0"?>
<!--
  MH850 brushless motor, as JSBSim's electric engine: shaft power = throttle x maximum power.
  Maximum shaft power calibrated so that wings-level flight at 13.5 m/s, 100 m needs about
  45 % of it (the paper: "only 45 % of the maximum power is required for level flight").
  The electric side (current, voltage, state of charge) is the battery model in Python
  (aircraft/battery.py), driven by the propeller torque and RPM computed here.
-->
<electric_engine name="MH850_motor">
  <power unit="WATTS"> 47.4 </power>
</electric_engine>
