<?xml version="1.0"?>
<!--
  MH850 flight control system.
  Commands (normalized to full elevon travel): fcs/elevator-cmd-norm, fcs/aileron-cmd-norm.
  Each command is saturated at +-0.2 (the paper's "elevator and aileron deflection saturation
  fixed to +-20 %"), then mixed into the two elevons (symmetric = elevator, antisymmetric =
  aileron; positive = trailing edge down):
      left  = elevator + aileron,    right = elevator - aileron,
  so a positive aileron rolls right.  The elevon servos are rate limited (300 deg/s, i.e.
  10 full-travel units per second, a typical micro servo at 0.12 s / 60 deg with margin) and
  clipped at full travel, +-30 deg.  The aerodynamic model reads the mixed positions back as
      fcs/elevator-pos-rad = (left + right) / 2 * 30 deg,
      fcs/aileron-pos-rad  = (left - right) / 2 * 30 deg.
-->
<system name="MH850_fcs">
  <property value="0.5235988">fcs/elevon-full-travel-rad</property>

  <channel name="Elevon mixing">
    <pure_gain name="fcs/elevator-cmd-sat">
      <input>fcs/elevator-cmd-norm</input>
      <gain>1.0</gain>
      <clipto> <min>-0.2</min> <max>0.2</max> </clipto>
    </pure_gain>
    <pure_gain name="fcs/aileron-cmd-sat">
      <input>fcs/aileron-cmd-norm</input>
      <gain>1.0</gain>
      <clipto> <min>-0.2</min> <max>0.2</max> </clipto>
    </pure_gain>
    <summer name="fcs/elevon-left-cmd">
      <input>fcs/elevator-cmd-sat</input>
      <input>fcs/aileron-cmd-sat</input>
    </summer>
    <summer name="fcs/elevon-right-cmd">
      <input>fcs/elevator-cmd-sat</input>
      <input>-fcs/aileron-cmd-sat</input>
    </summer>
    <actuator name="fcs/elevon-left-pos-norm">
      <input>fcs/elevon-left-cmd</input>
      <rate_limit>10.0</rate_limit>
      <clipto> <min>-1.0</min> <max>1.0</max> </clipto>
    </actuator>
    <actuator name="fcs/elevon-right-pos-norm">
      <input>fcs/elevon-right-cmd</input>
      <rate_limit>10.0</rate_limit>
      <clipto> <min>-1.0</min> <max>1.0</max> </clipto>
    </actuator>
    <fcs_function name="fcs/elevator-pos-rad">
      <function>
        <product>
          <value>0.5</value>
          <sum>
            <property>fcs/elevon-left-pos-norm</property>
            <property>fcs/elevon-right-pos-norm</property>
          </sum>
          <property>fcs/elevon-full-travel-rad</property>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="fcs/aileron-pos-rad">
      <function>
        <product>
          <value>0.5</value>
          <difference>
            <property>fcs/elevon-left-pos-norm</property>
            <property>fcs/elevon-right-pos-norm</property>
          </difference>
          <property>fcs/elevon-full-travel-rad</property>
        </product>
      </function>
    </fcs_function>
  </channel>
</system>
