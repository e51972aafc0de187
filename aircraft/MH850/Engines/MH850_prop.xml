<?xml version="1.0"?>
<!--
  MH850 propeller: 7 in, two blades, fixed pitch, Clark Y section (the paper: "a Clark-YM15
  airfoil").  Thrust and power coefficients against advance ratio J = V / (n D) are those of
  JSBSim's engine/prop_Clark_Y7570.xml (simulated Clark Y McCauley 7570), used unchanged:
  the coefficients are non-dimensional, so geometric scaling keeps them.
  ixx: (1/12) m D^2 = 2.4e-5 kg m^2 for a uniform 9 g, 0.1778 m blade pair; real blades
  taper toward the tip (about half of that), plus the outrunner's rotor: 1.5e-5 kg m^2.
-->
<propeller name="MH850_prop">
  <ixx unit="KG*M2"> 1.5e-5 </ixx>
  <diameter unit="IN"> 7.0 </diameter>
  <numblades> 2 </numblades>
  <gearratio> 1.0 </gearratio>
  <table name="C_THRUST" type="internal">
    <tableData>
      0.0   0.108
      0.2   0.104
      0.4   0.100
      0.6   0.080
      0.8   0.052
      1.0   0.020
      1.11  0.000
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
      0.0   0.080
      0.2   0.075
      0.4   0.069
      0.6   0.061
      0.8   0.050
      1.0   0.022
      1.11  0.000
    </tableData>
  </table>
</propeller>
