s# kinefit built-in sensor set "v3-clusters": three position sensors (markers) on every
# segment, 21 in all, for marker-based calibration (thesis 6.3, "Gelenkzentrum bei
# Positionssensoren"): three markers not on one line make a virtual combined sensor by the
# rigid fit of appendix 11.3. Thigh and shank carry a lateral plate (≈ 7 × 12 cm), the
# pelvis the ASIS/sacrum triangle, the foot heel and first/fifth metatarsal heads.
# Positions in the segment frame (1 lateral left→right, 2 forward, 3 up), metres.
kinefit_sensors: 1
name: v3-clusters
sensors:
  - {name: Pelvis1,    type: position, segment: Pelvis,    position: [-0.115, 0.055, 0.07]}   # left ASIS
  - {name: Pelvis2,    type: position, segment: Pelvis,    position: [0.115, 0.055, 0.07]}    # right ASIS
  - {name: Pelvis3,    type: position, segment: Pelvis,    position: [0.0, -0.11, 0.09]}      # sacrum
  - {name: LThigh1,    type: position, segment: LThigh,    position: [-0.085, 0.03, -0.17]}   # lateral thigh plate
  - {name: LThigh2,    type: position, segment: LThigh,    position: [-0.085, -0.04, -0.22]}
  - {name: LThigh3,    type: position, segment: LThigh,    position: [-0.08, 0.035, -0.29]}
  - {name: LLowerLeg1, type: position, segment: LLowerLeg, position: [-0.065, 0.03, -0.12]}   # lateral shank plate
  - {name: LLowerLeg2, type: position, segment: LLowerLeg, position: [-0.065, -0.035, -0.17]}
  - {name: LLowerLeg3, type: position, segment: LLowerLeg, position: [-0.06, 0.03, -0.24]}
  - {name: LFoot1,     type: position, segment: LFoot,     position: [-0.005, -0.05, -0.05]}  # heel
  - {name: LFoot2,     type: position, segment: LFoot,     position: [0.025, 0.14, -0.05]}    # 1st metatarsal head
  - {name: LFoot3,     type: position, segment: LFoot,     position: [-0.045, 0.12, -0.045]}  # 5th metatarsal head
  - {name: RThigh1,    type: position, segment: RThigh,    position: [0.085, 0.03, -0.17]}
  - {name: RThigh2,    type: position, segment: RThigh,    position: [0.085, -0.04, -0.22]}
  - {name: RThigh3,    type: position, segment: RThigh,    position: [0.08, 0.035, -0.29]}
  - {name: RLowerLeg1, type: position, segment: RLowerLeg, position: [0.065, 0.03, -0.12]}
  - {name: RLowerLeg2, type: position, segment: RLowerLeg, position: [0.065, -0.035, -0.17]}
  - {name: RLowerLeg3, type: position, segment: RLowerLeg, position: [0.06, 0.03, -0.24]}
  - {name: RFoot1,     type: position, segment: RFoot,     position: [0.005, -0.05, -0.05]}
  - {name: RFoot2,     type: position, segment: RFoot,     position: [-0.025, 0.14, -0.05]}
  - {name: RFoot3,     type: position, segment: RFoot,     position: [0.045, 0.12, -0.045]}
