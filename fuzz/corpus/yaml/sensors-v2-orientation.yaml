s# kinefit built-in sensor set "v2-orientation": the thesis's orientation-sensor variant
# (9.4): orientation sensors (inertial units) on the six limb segments and one combined
# sensor on the pelvis, which fixes the model's position (orientation sensors alone never
# do, 5.3). Poses as in v2-combined.
kinefit_sensors: 1
name: v2-orientation
sensors:
  - {name: Pelvis,    type: combined,    segment: Pelvis,    position: [0.0, -0.11, 0.08],   bryant_deg: [-10, 0, 180]}
  - {name: LThigh,    type: orientation, segment: LThigh,    position: [-0.08, 0.02, -0.22], bryant_deg: [0, -90, 5]}
  - {name: LLowerLeg, type: orientation, segment: LLowerLeg, position: [-0.06, 0.02, -0.18], bryant_deg: [0, -90, -5]}
  - {name: LFoot,     type: orientation, segment: LFoot,     position: [-0.01, 0.06, -0.02], bryant_deg: [20, 0, 0]}
  - {name: RThigh,    type: orientation, segment: RThigh,    position: [0.08, 0.02, -0.22],  bryant_deg: [0, 90, -5]}
  - {name: RLowerLeg, type: orientation, segment: RLowerLeg, position: [0.06, 0.02, -0.18],  bryant_deg: [0, 90, 5]}
  - {name: RFoot,     type: orientation, segment: RFoot,     position: [0.01, 0.06, -0.02],  bryant_deg: [20, 0, 0]}
