<?xml version="1.0"?>
<!--
  MH850 flying-wing mini-UAV (MicroHawk family, Politecnico di Torino) for JSBSim.
  The MH850 aerodynamic database is not published.  This model uses the Skywalker X8
  flying-wing coefficients of Gryte et al., "Aerodynamic modeling of the Skywalker X8
  fixed-wing UAV", ICUAS 2018 (non-dimensional, used unchanged unless marked calibrated),
  on a 0.85 m span; mass, inertia, drag, pitch moment and motor power are calibrated to the
  paper's trim, power and endurance figures.  Every number and its source: README.md.
-->
<fdm_config name="MH850" version="2.0" release="BETA">
  <fileheader>
    <author>mh850-smpc project</author>
    <description>MH850 flying wing, 0.85 m span, elevons, electric pusher</description>
    <reference refID="Gryte2018" author="K. Gryte et al." title="Aerodynamic modeling of the Skywalker X8 Fixed-Wing Unmanned Aerial Vehicle" date="2018"/>
    <reference refID="BeardMcLain2012" author="R. W. Beard, T. W. McLain" title="Small Unmanned Aircraft: Theory and Practice, appendix E" date="2012"/>
  </fileheader>

  <!-- The paper's assumptions: rigid body, flat non-rotating Earth.  WGS-84 shape, no
       rotation (which also keeps the position still while trim holds the airframe). -->
  <planet name="Earth, non-rotating">
    <semimajor_axis unit="M"> 6378137.0 </semimajor_axis>
    <semiminor_axis unit="M"> 6356752.314245 </semiminor_axis>
    <rotation_rate unit="RAD/SEC"> 0.0 </rotation_rate>
    <GM unit="FT3/SEC2"> 14.0764417572E15 </GM>
    <J2> 0.0 </J2>
  </planet>

  <metrics>
    <wingarea unit="M2"> 0.15272 </wingarea>
    <wingspan unit="M"> 0.85 </wingspan>
    <chord unit="M"> 0.17968 </chord>
    <htailarea unit="M2"> 0.0 </htailarea>
    <htailarm unit="M"> 0.0 </htailarm>
    <vtailarea unit="M2"> 0.0 </vtailarea>
    <vtailarm unit="M"> 0.0 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> -0.1 </x> <y> 0.0 </y> <z> 0.02 </z> </location>
    <location name="VRP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 0.021005 </ixx>
    <iyy unit="KG*M2"> 0.010548 </iyy>
    <izz unit="KG*M2"> 0.031352 </izz>
    <ixz unit="KG*M2"> 0.000275 </ixz>
    <emptywt unit="KG"> 0.80 </emptywt>
    <location name="CG" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <contact type="STRUCTURE" name="NOSE_SKID">
      <location unit="M"> <x> -0.25 </x> <y> 0.0 </y> <z> -0.05 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 400 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 40 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="LEFT_TIP">
      <location unit="M"> <x> 0.10 </x> <y> -0.425 </y> <z> -0.03 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 400 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 40 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_TIP">
      <location unit="M"> <x> 0.10 </x> <y> 0.425 </y> <z> -0.03 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 400 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 40 </damping_coeff>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="MH850_motor">
      <thruster file="MH850_prop">
        <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
        <sense> 1 </sense>
      </thruster>
    </engine>
  </propulsion>

  <system file="MH850_fcs"/>

  <aerodynamics>
    <function name="aero/function/CD0">
      <description>Zero-lift drag: X8 C_D0 = 0.0197 plus payload, fuselage and low-Reynolds
        increment, calibrated to the paper's 70 min endurance (see README)</description>
      <value> 0.0594 </value>
    </function>

    <axis name="DRAG">
      <function name="aero/coefficient/CD_alpha_beta">
        <description>Drag polar C_D0 + C_Da1 a + C_Da2 a^2 + C_Db1 b + C_Db2 b^2 (X8; C_D0 calibrated)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <sum>
            <property>aero/function/CD0</property>
            <product><value>0.0790915</value><property>aero/alpha-rad</property></product>
            <product><value>1.0554700</value><property>aero/alpha-rad</property><property>aero/alpha-rad</property></product>
            <product><value>-0.0058430</value><property>aero/beta-rad</property></product>
            <product><value>0.1478119</value><property>aero/beta-rad</property><property>aero/beta-rad</property></product>
          </sum>
        </product>
      </function>
      <function name="aero/coefficient/CD_de">
        <description>Drag due to elevon deflection, C_Dde = 0.06335 (X8) times |de|</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <abs><property>fcs/elevator-pos-rad</property></abs>
          <value>0.0633474</value>
        </product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/coefficient/CY_beta">
        <description>Side force due to sideslip, C_Yb = -0.22387 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/beta-rad</property>
          <value>-0.2238722</value>
        </product>
      </function>
      <function name="aero/coefficient/CY_p">
        <description>Side force due to roll rate, C_Yp = -0.13736 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.1373551</value>
        </product>
      </function>
      <function name="aero/coefficient/CY_r">
        <description>Side force due to yaw rate, C_Yr = 0.08387 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.0838688</value>
        </product>
      </function>
      <function name="aero/coefficient/CY_da">
        <description>Side force due to aileron, C_Yda = 0.04328 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>0.0432764</value>
        </product>
      </function>
    </axis>
    <axis name="LIFT">
      <function name="aero/coefficient/CL_alpha">
        <description>Lift due to alpha with stall blend (X8 C_L0, C_La; Beard-McLain blend M=50, alpha0=0.4712)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
           -0.40  -1.48705
           -0.38  -1.42872
           -0.36  -1.35626
           -0.34  -1.27866
           -0.32  -1.19924
           -0.30  -1.11918
           -0.28  -1.03889
           -0.26  -0.95853
           -0.24  -0.87814
           -0.22  -0.79773
           -0.20  -0.71733
           -0.18  -0.63692
           -0.16  -0.55652
           -0.14  -0.47611
           -0.12  -0.39570
           -0.10  -0.31530
           -0.08  -0.23489
           -0.06  -0.15448
           -0.04  -0.07408
           -0.02   0.00633
            0.00   0.08674
            0.02   0.16714
            0.04   0.24755
            0.06   0.32796
            0.08   0.40836
            0.10   0.48877
            0.12   0.56917
            0.14   0.64958
            0.16   0.72999
            0.18   0.81039
            0.20   0.89080
            0.22   0.97120
            0.24   1.05161
            0.26   1.13199
            0.28   1.21235
            0.30   1.29262
            0.32   1.37262
            0.34   1.45189
            0.36   1.52906
            0.38   1.60039
            0.40   1.65572
            0.42   1.66967
            0.44   1.59045
            0.46   1.36063
            0.48   1.02004
            0.50   0.72780
            0.52   0.56872
            0.54   0.50950
            0.56   0.49981
            0.58   0.51071
            0.60   0.52941
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/coefficient/CL_q">
        <description>Lift due to pitch rate, C_Lq = 3.87 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>3.87</value>
        </product>
      </function>
      <function name="aero/coefficient/CL_de">
        <description>Lift due to elevator, C_Lde = 0.27807 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>0.2780736</value>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/coefficient/Cl_beta">
        <description>Roll due to sideslip, C_lb = -0.08490 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>-0.0848963</value>
        </product>
      </function>
      <function name="aero/coefficient/Cl_p">
        <description>Roll damping, C_lp = -0.40420 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.404198</value>
        </product>
      </function>
      <function name="aero/coefficient/Cl_r">
        <description>Roll due to yaw rate, C_lr = 0.05552 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.0555206</value>
        </product>
      </function>
      <function name="aero/coefficient/Cl_da">
        <description>Roll due to aileron, C_lda = 0.12019 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>0.1201881</value>
        </product>
      </function>
      <function name="aero/coefficient/Cl_prop_torque_trim">
        <description>Built-in roll trim equal and opposite to the propeller reaction torque
          (a rigging offset, as flown on the real airframe), so that wings-level trim needs no aileron;
          the torque itself is still what drives the battery model.</description>
        <product>
          <value>-1.0</value>
          <property>moments/l-prop-lbsft</property>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/coefficient/Cm_0">
        <description>Pitch moment at zero alpha, C_m0 = 0.01802 (calibrated: zero-elevon trim at mid-envelope alpha)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <value>0.0180184</value>
        </product>
      </function>
      <function name="aero/coefficient/Cm_alpha">
        <description>Pitch stiffness, C_ma = -0.12 (calibrated: 3 % static margin, elevon authority over the envelope)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/alpha-rad</property>
          <value>-0.12</value>
        </product>
      </function>
      <function name="aero/coefficient/Cm_q">
        <description>Pitch damping, C_mq = -1.30124 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>-1.3012370</value>
        </product>
      </function>
      <function name="aero/coefficient/Cm_de">
        <description>Pitch due to elevator, C_mde = -0.2292 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>-0.2292</value>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/coefficient/Cn_beta">
        <description>Yaw due to sideslip, C_nb = 0.0283 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>0.0283</value>
        </product>
      </function>
      <function name="aero/coefficient/Cn_p">
        <description>Yaw due to roll rate, C_np = 0.004366 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>0.0043655</value>
        </product>
      </function>
      <function name="aero/coefficient/Cn_r">
        <description>Yaw damping, C_nr = -0.072 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>-0.072</value>
        </product>
      </function>
      <function name="aero/coefficient/Cn_da">
        <description>Yaw due to aileron, C_nda = -0.00339 (X8)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>-0.00339</value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
