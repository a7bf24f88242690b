s# kinefit built-in sensor set "v1-markers": the thesis's variant 1 (9.3), 15 position
# sensors in a Helen-Hayes-like layout placed on the skin: 3 on the pelvis, 2 on each
# thigh, shank and foot, never collinear with the segment's proximal joint, so every
# segment is observable (5.3). Positions in the segment frame, metres.
kinefit_sensors: 1
name: v1-markers
sensors:
  - {name: Pelvis1,    type: position, segment: Pelvis,    position: [-0.115, 0.055, 0.07]}   # left ASIS
  - {name: Pelvis2,    type: position, segment: Pelvis,    position: [0.115, 0.055, 0.07]}    # right ASIS
  - {name: Pelvis3,    type: position, segment: Pelvis,    position: [0.0, -0.11, 0.09]}     # sacrum
  - {name: LThigh1,    type: position, segment: LThigh,    position: [-0.075, 0.0, -0.20]}   # lateral mid-thigh
  - {name: LThigh2,    type: position, segment: LThigh,    position: [-0.03, 0.065, -0.32]}  # anterior distal thigh
  - {name: RThigh1,    type: position, segment: RThigh,    position: [0.075, 0.0, -0.20]}
  - {name: RThigh2,    type: position, segment: RThigh,    position: [0.03, 0.065, -0.32]}
  - {name: LLowerLeg1, type: position, segment: LLowerLeg, position: [-0.06, 0.0, -0.17]}    # lateral mid-shank
  - {name: LLowerLeg2, type: position, segment: LLowerLeg, position: [-0.01, 0.05, -0.26]}   # tibial crest
  - {name: RLowerLeg1, type: position, segment: RLowerLeg, position: [0.06, 0.0, -0.17]}
  - {name: RLowerLeg2, type: position, segment: RLowerLeg, position: [0.01, 0.05, -0.26]}
  - {name: LFoot1,     type: position, segment: LFoot,     position: [-0.01, -0.05, -0.05]}  # heel
  - {name: LFoot2,     type: position, segment: LFoot,     position: [-0.02, 0.14, -0.05]}   # 2nd metatarsal head
  - {name: RFoot1,     type: position, segment: RFoot,     position: [0.01, -0.05, -0.05]}
  - {name: RFoot2,     type: position, segment: RFoot,     position: [0.02, 0.14, -0.05]}
