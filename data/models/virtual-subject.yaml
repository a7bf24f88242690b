# kinefit built-in model "virtual-subject": a virtual person who is not the generic
# lower-limb model, for the main job (kinefit demo) and calibration examples. Longer
# segments (thigh 0.45/0.44 m, shank 0.37/0.365 m, hips 0.16 m apart, feet 0.22 m) and the
# v3-clusters markers (three per segment) displaced on their segments by up to 2 cm, so
# that calibrating the generic model from this subject's exercises has something to find.
# Its truth is exact: synthesise with it (kinefit synth --model virtual-subject), calibrate
# the generic model (kinefit calibrate --model lower-limb --sensors v3-clusters).
kinefit_model: 1
name: virtual-subject
segments:
  - {name: Pelvis, length: 0.16}
  - {name: LThigh, length: 0.45}
  - {name: LLowerLeg, length: 0.37}
  - {name: LFoot, length: 0.22}
  - {name: RThigh, length: 0.44}
  - {name: RLowerLeg, length: 0.365}
  - {name: RFoot, length: 0.22}
joints:
  - name: LHip
    type: ball
    parent: Pelvis
    child: LThigh
    parent_frame: {position: [-0.08, 0, 0]}
    child_frame: {position: [0, 0, 0]}
  - name: LKnee
    type: ball
    parent: LThigh
    child: LLowerLeg
    parent_frame: {position: [0, 0, -0.45]}
    child_frame: {position: [0, 0, 0]}
  - name: LAnkle
    type: ball
    parent: LLowerLeg
    child: LFoot
    parent_frame: {position: [0, 0, -0.37]}
    child_frame: {position: [0, 0, 0]}
  - name: RHip
    type: ball
    parent: Pelvis
    child: RThigh
    parent_frame: {position: [0.08, 0, 0]}
    child_frame: {position: [0, 0, 0]}
  - name: RKnee
    type: ball
    parent: RThigh
    child: RLowerLeg
    parent_frame: {position: [0, 0, -0.44]}
    child_frame: {position: [0, 0, 0]}
  - name: RAnkle
    type: ball
    parent: RLowerLeg
    child: RFoot
    parent_frame: {position: [0, 0, -0.365]}
    child_frame: {position: [0, 0, 0]}
sensors:
  - {name: Pelvis1, type: position, segment: Pelvis, position: [-0.1321, 0.0804, 0.0896]}
  - {name: Pelvis2, type: position, segment: Pelvis, position: [0.1459, 0.0758, 0.0942]}
  - {name: Pelvis3, type: position, segment: Pelvis, position: [0.0069, -0.1229, 0.0804]}
  - {name: LThigh1, type: position, segment: LThigh, position: [-0.1021, 0.0242, -0.1779]}
  - {name: LThigh2, type: position, segment: LThigh, position: [-0.1054, -0.0593, -0.2285]}
  - {name: LThigh3, type: position, segment: LThigh, position: [-0.0846, 0.0231, -0.3405]}
  - {name: LLowerLeg1, type: position, segment: LLowerLeg, position: [-0.0572, 0.0248, -0.1208]}
  - {name: LLowerLeg2, type: position, segment: LLowerLeg, position: [-0.0658, -0.0345, -0.1715]}
  - {name: LLowerLeg3, type: position, segment: LLowerLeg, position: [-0.0755, 0.0453, -0.2805]}
  - {name: LFoot1, type: position, segment: LFoot, position: [-0.0154, -0.0385, -0.0451]}
  - {name: LFoot2, type: position, segment: LFoot, position: [0.033, 0.1661, -0.0429]}
  - {name: LFoot3, type: position, segment: LFoot, position: [-0.0363, 0.1342, -0.0715]}
  - {name: RThigh1, type: position, segment: RThigh, position: [0.0924, 0.0236, -0.1729]}
  - {name: RThigh2, type: position, segment: RThigh, position: [0.0795, -0.058, -0.2245]}
  - {name: RThigh3, type: position, segment: RThigh, position: [0.0784, 0.0226, -0.3329]}
  - {name: RLowerLeg1, type: position, segment: RLowerLeg, position: [0.0766, 0.0245, -0.1181]}
  - {name: RLowerLeg2, type: position, segment: RLowerLeg, position: [0.0809, -0.0341, -0.1692]}
  - {name: RLowerLeg3, type: position, segment: RLowerLeg, position: [0.0628, 0.0447, -0.2767]}
  - {name: RFoot1, type: position, segment: RFoot, position: [-0.0077, -0.0385, -0.044]}
  - {name: RFoot2, type: position, segment: RFoot, position: [-0.033, 0.1661, -0.044]}
  - {name: RFoot3, type: position, segment: RFoot, position: [0.0594, 0.1342, -0.0715]}
