s# kinefit built-in sensor set "v2-combined": the thesis's variant 2 (9.4), one combined
# (6-DOF, e.g. A.R.T. target) sensor per segment, 7 in all. Poses in the segment frame:
# position in metres, orientation as Bryant 1-2-3 angles in degrees (targets are mounted
# laterally or on the back, not aligned with the segment axes).
kinefit_sensors: 1
name: v2-combined
sensors:
  - {name: Pelvis,    type: combined, segment: Pelvis,    position: [0.0, -0.11, 0.08],    bryant_deg: [-10, 0, 180]}
  - {name: LThigh,    type: combined, segment: LThigh,    position: [-0.08, 0.02, -0.22],  bryant_deg: [0, -90, 5]}
  - {name: LLowerLeg, type: combined, segment: LLowerLeg, position: [-0.06, 0.02, -0.18],  bryant_deg: [0, -90, -5]}
  - {name: LFoot,     type: combined, segment: LFoot,     position: [-0.01, 0.06, -0.02],  bryant_deg: [20, 0, 0]}
  - {name: RThigh,    type: combined, segment: RThigh,    position: [0.08, 0.02, -0.22],   bryant_deg: [0, 90, -5]}
  - {name: RLowerLeg, type: combined, segment: RLowerLeg, position: [0.06, 0.02, -0.18],   bryant_deg: [0, 90, 5]}
  - {name: RFoot,     type: combined, segment: RFoot,     position: [0.01, 0.06, -0.02],   bryant_deg: [20, 0, 0]}
