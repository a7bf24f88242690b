m# kinefit built-in model "lower-limb": the thesis's reduced lower-limb model (4.3).
# 7 segments, 6 ball joints, 24 DOF. Dimensions from the thesis's table 9-3 (thigh
# 0.4097 m, shank 0.3430 m, hip-centre distance 0.1393 m); the foot is a plausible adult
# foot (ankle to toe tip 0.20 m).
#
# Frames (docs/notation.md): 1-axis lateral (left to right), 2-axis forward, 3-axis up
# along the bone (distal to proximal joint). Each segment's frame coincides with its
# proximal joint frame; the reference posture (all joint rotations identity) is upright
# standing with straight legs, so joint angles are zero there.
kinefit_model: 1
name: lower-limb
segments:
  - {name: Pelvis, length: 0.1393}   # origin midway between the hip centres
  - {name: LThigh}                   # origin at the hip centre
  - {name: LLowerLeg}                # origin at the knee centre
  - {name: LFoot, length: 0.20}      # origin at the ankle centre
  - {name: RThigh}
  - {name: RLowerLeg}
  - {name: RFoot, length: 0.20}
joints:
  - {name: LHip,   type: ball, parent: Pelvis,    child: LThigh,    parent_frame: {position: [-0.06965, 0, 0]}}
  - {name: LKnee,  type: ball, parent: LThigh,    child: LLowerLeg, parent_frame: {position: [0, 0, -0.4097]}}
  - {name: LAnkle, type: ball, parent: LLowerLeg, child: LFoot,     parent_frame: {position: [0, 0, -0.3430]}}
  - {name: RHip,   type: ball, parent: Pelvis,    child: RThigh,    parent_frame: {position: [0.06965, 0, 0]}}
  - {name: RKnee,  type: ball, parent: RThigh,    child: RLowerLeg, parent_frame: {position: [0, 0, -0.4097]}}
  - {name: RAnkle, type: ball, parent: RLowerLeg, child: RFoot,     parent_frame: {position: [0, 0, -0.3430]}}
