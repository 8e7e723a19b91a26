# Candidate drives for the joints of the bundled lbr2, for `limit-check size` (planner.sizing).
# Each candidate is a harmonic drive component set plus a frameless motor; the figures are what
# the robot YAML needs (at the motor shaft unless noted).
#
# Where the numbers come from -- read the marks, not every figure is a datasheet value:
#  [C] cited: Harmonic Drive LLC, "Cup Type Component Sets & Housed Units, CSF & CSG Series"
#      (catalogue): the sizes and ratios offered (its ratcheting-torque tables list CSF sizes
#      14-100 with ratios 30-160, CSG sizes 14-40 with ratios 50-160: e.g. CSF-14 30..100,
#      CSF-17 30..120, CSF/CSG-20 and -25 up to 160); "the CSG achieved a 30 % increase in
#      torque capacity" over the CSF and L10 life 10,000 h (CSG) against 7,000 h (CSF).
#  [R] recalled from that catalogue's rating table, not re-read for this file (verify before
#      use): limit for repeated peak torque of the CSF at the ratio given (size 14 ratio 100:
#      28 Nm, 17/100: 54, 20/160: 92, 20/120: 87, 25/160: 176, 25/120: 167, 32/160: 372 Nm) and
#      the wave generator's moment of inertia (size 14: 0.033e-4, 17: 0.079e-4, 20: 0.193e-4,
#      25: 0.413e-4, 32: 1.69e-4 kg m^2).
#  [E] estimates: CSG repeated peak torques = 1.3 x the CSF's (from [C]); the frameless motors
#      (38/50/70/85 mm stator OD, in the style of TQ RoboDrive ILM, Kollmorgen KBM/TBM or maxon
#      EC frameless motors of those diameters: peak torque, rotor inertia, speed limit as in
#      the lbr2 YAML for 38-70 mm, scaled for 85 mm); the joint stiffness (gear in series with
#      a torque sensor, the lbr2 YAML's value for the size, +15 % for the stiffer CSG tooth);
#      mass (component set + motor kit + sensor share, kg) and cost (EUR, list-price order of
#      magnitude). rotor_inertia = motor rotor + wave generator [R].
#  max_deflection = 1.1 max_joint_torque / stiffness (the lbr2 YAML's rule).
#
# Not a product recommendation: check the current datasheets before building anything.
sources:
  - "Harmonic Drive LLC, CSF & CSG Series catalogue (cup type component sets and housed units): rating table, ratcheting torque tables, 'the CSG achieved a 30% increase in torque capacity'"
  - "frameless motor figures: estimates of the order of TQ RoboDrive ILM / Kollmorgen KBM, TBM / maxon EC frameless catalogues"
drives:
  # ---- size 25/32: shoulder (a1, a2) ------------------------------------------------------
  - name: CSF-25-160 + 50 mm motor
    reduction: 160                    # [C]
    rotor_inertia: 8.1e-5             # 4.0e-5 rotor [E] + 4.13e-5 wave generator [R]
    max_motor_torque: 0.9             # [E]
    max_motor_velocity: 750           # [E] ~7200 rpm
    stiffness: 1.2e+4                 # [E]
    max_joint_torque: 176             # [R] CSF-25-160 repeated peak
    max_deflection: 0.0161
    mass: 1.6                         # [E]
    cost: 1500                        # [E]
    source: "gear [C][R], motor [E]"
  - name: CSF-25-160 + 70 mm motor    # the lbr2 YAML's a1/a2 drive
    reduction: 160
    rotor_inertia: 1.2e-4             # 7.9e-5 rotor [E] + 4.13e-5 wave generator [R]
    max_motor_torque: 1.5
    max_motor_velocity: 750
    stiffness: 1.2e+4
    max_joint_torque: 176
    max_deflection: 0.0161
    mass: 2.0
    cost: 1900
    source: "gear [C][R], motor [E]"
  - name: CSG-25-120 + 70 mm motor
    reduction: 120                    # [C]
    rotor_inertia: 1.2e-4
    max_motor_torque: 1.5
    max_motor_velocity: 750
    stiffness: 1.38e+4
    max_joint_torque: 217             # 1.3 x CSF-25-120's 167 [E]
    max_deflection: 0.0173
    mass: 2.0
    cost: 2300
    source: "gear [C][R][E], motor [E]"
  - name: CSG-25-160 + 70 mm motor
    reduction: 160
    rotor_inertia: 1.2e-4
    max_motor_torque: 1.5
    max_motor_velocity: 750
    stiffness: 1.38e+4
    max_joint_torque: 229             # 1.3 x 176 [E]
    max_deflection: 0.0183
    mass: 2.0
    cost: 2300
    source: "gear [C][R][E], motor [E]"
  - name: CSG-25-120 + 85 mm motor
    reduction: 120
    rotor_inertia: 1.9e-4             # 1.5e-4 rotor [E] + 4.13e-5 wave generator [R]
    max_motor_torque: 2.6
    max_motor_velocity: 680
    stiffness: 1.38e+4
    max_joint_torque: 217             # 1.3 x CSF-25-120's 167 [E]
    max_deflection: 0.0173
    mass: 2.8
    cost: 2900
    source: "gear [C][R][E], motor [E]"
  - name: CSG-32-160 + 85 mm motor
    reduction: 160
    rotor_inertia: 3.2e-4             # 1.5e-4 rotor [E] + 1.69e-4 wave generator [R]
    max_motor_torque: 2.6
    max_motor_velocity: 680
    stiffness: 2.3e+4
    max_joint_torque: 484             # 1.3 x CSF-32-160's 372 [E]
    max_deflection: 0.0231
    mass: 3.4
    cost: 3300
    source: "gear [C][R][E], motor [E]"
  # ---- size 20/25: elbow (a3, a4) ---------------------------------------------------------
  - name: CSF-20-160 + 50 mm motor    # the lbr2 YAML's a3/a4 drive (torque limit 100 there)
    reduction: 160
    rotor_inertia: 6.0e-5             # 4.1e-5 rotor [E] + 1.93e-5 wave generator [R]
    max_motor_torque: 0.9
    max_motor_velocity: 750
    stiffness: 1.0e+4
    max_joint_torque: 92              # [R] CSF-20-160 repeated peak
    max_deflection: 0.0101
    mass: 1.1
    cost: 1300
    source: "gear [C][R], motor [E]"
  - name: CSF-20-120 + 50 mm motor
    reduction: 120
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    stiffness: 1.0e+4
    max_joint_torque: 87              # [R]
    max_deflection: 0.0096
    mass: 1.1
    cost: 1300
    source: "gear [C][R], motor [E]"
  - name: CSG-20-160 + 50 mm motor
    reduction: 160
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    stiffness: 1.15e+4
    max_joint_torque: 120             # 1.3 x 92 [E]
    max_deflection: 0.0115
    mass: 1.1
    cost: 1600
    source: "gear [C][R][E], motor [E]"
  # ---- size 14/17/20: wrist (a5, a6, a7) --------------------------------------------------
  - name: CSF-14-100 + 38 mm motor    # the lbr2 YAML's a6/a7 drive (torque limit 30 there)
    reduction: 100                    # [C]
    rotor_inertia: 1.5e-5             # 1.2e-5 rotor [E] + 0.33e-5 wave generator [R]
    max_motor_torque: 0.35
    max_motor_velocity: 900
    stiffness: 3.0e+3
    max_joint_torque: 28              # [R] CSF-14-100 repeated peak
    max_deflection: 0.0103
    mass: 0.5
    cost: 900
    source: "gear [C][R], motor [E]"
  - name: CSF-17-100 + 38 mm motor
    reduction: 100
    rotor_inertia: 2.0e-5             # 1.2e-5 rotor [E] + 0.79e-5 wave generator [R]
    max_motor_torque: 0.35
    max_motor_velocity: 900
    stiffness: 4.0e+3
    max_joint_torque: 54              # [R] CSF-17-100 repeated peak
    max_deflection: 0.0149
    mass: 0.7
    cost: 1050
    source: "gear [C][R], motor [E]"
  - name: CSF-17-100 + 50 mm motor    # the lbr2 YAML's a5 drive
    reduction: 100
    rotor_inertia: 3.0e-5             # 2.2e-5 rotor [E] + 0.79e-5 wave generator [R]
    max_motor_torque: 0.6
    max_motor_velocity: 800
    stiffness: 4.0e+3
    max_joint_torque: 54
    max_deflection: 0.0149
    mass: 0.9
    cost: 1200
    source: "gear [C][R], motor [E]"
  - name: CSG-20-100 + 50 mm motor
    reduction: 100
    rotor_inertia: 4.1e-5             # 2.2e-5 rotor [E] + 1.93e-5 wave generator [R]
    max_motor_torque: 0.6
    max_motor_velocity: 800
    stiffness: 1.15e+4
    max_joint_torque: 107             # 1.3 x CSF-20-100's 82 [R][E]
    max_deflection: 0.0102
    mass: 1.1
    cost: 1550
    source: "gear [C][R][E], motor [E]"
joints:
  a1: [CSF-25-160 + 50 mm motor, CSF-25-160 + 70 mm motor, CSG-25-120 + 70 mm motor, CSG-25-160 + 70 mm motor, CSG-25-120 + 85 mm motor, CSG-32-160 + 85 mm motor]
  a2: [CSF-25-160 + 50 mm motor, CSF-25-160 + 70 mm motor, CSG-25-120 + 70 mm motor, CSG-25-160 + 70 mm motor, CSG-25-120 + 85 mm motor, CSG-32-160 + 85 mm motor]
  a3: [CSF-20-160 + 50 mm motor, CSF-20-120 + 50 mm motor, CSG-20-160 + 50 mm motor, CSF-25-160 + 70 mm motor]
  a4: [CSF-20-160 + 50 mm motor, CSF-20-120 + 50 mm motor, CSG-20-160 + 50 mm motor, CSF-25-160 + 70 mm motor]
  a5: [CSF-17-100 + 38 mm motor, CSF-17-100 + 50 mm motor, CSG-20-100 + 50 mm motor]
  a6: [CSF-14-100 + 38 mm motor, CSF-17-100 + 38 mm motor, CSF-17-100 + 50 mm motor]
  a7: [CSF-14-100 + 38 mm motor, CSF-17-100 + 38 mm motor, CSF-17-100 + 50 mm motor]
