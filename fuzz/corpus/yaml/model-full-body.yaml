m# kinefit built-in model "full-body": 15 segments, 14 ball joints, 48 DOF — the
# lower-limb model plus trunk, head and arms, with plausible adult dimensions. Frames as
# in lower-limb (1 lateral left→right, 2 forward, 3 up along the bone); reference posture:
# upright standing, arms hanging. It exists to show that a bigger model is a file, not
# new code, and for the benchmarks of cost against model size; it ships no sensor set.
kinefit_model: 1
name: full-body
segments:
  - {name: Pelvis, length: 0.1393}
  - {name: LThigh}
  - {name: LLowerLeg}
  - {name: LFoot, length: 0.20}
  - {name: RThigh}
  - {name: RLowerLeg}
  - {name: RFoot, length: 0.20}
  - {name: Trunk, length: 0.48}    # origin at the lumbosacral joint; 3-axis up to the neck
  - {name: Head, length: 0.22}
  - {name: LUpperArm}
  - {name: LForearm}
  - {name: LHand, length: 0.18}
  - {name: RUpperArm}
  - {name: RForearm}
  - {name: RHand, length: 0.18}
joints:
  - {name: LHip,      type: ball, parent: Pelvis,    child: LThigh,    parent_frame: {position: [-0.06965, 0, 0]}}
  - {name: LKnee,     type: ball, parent: LThigh,    child: LLowerLeg, parent_frame: {position: [0, 0, -0.4097]}}
  - {name: LAnkle,    type: ball, parent: LLowerLeg, child: LFoot,     parent_frame: {position: [0, 0, -0.3430]}}
  - {name: RHip,      type: ball, parent: Pelvis,    child: RThigh,    parent_frame: {position: [0.06965, 0, 0]}}
  - {name: RKnee,     type: ball, parent: RThigh,    child: RLowerLeg, parent_frame: {position: [0, 0, -0.4097]}}
  - {name: RAnkle,    type: ball, parent: RLowerLeg, child: RFoot,     parent_frame: {position: [0, 0, -0.3430]}}
  - {name: Lumbar,    type: ball, parent: Pelvis,    child: Trunk,     parent_frame: {position: [0, -0.03, 0.09]}}
  - {name: Neck,      type: ball, parent: Trunk,     child: Head,      parent_frame: {position: [0, 0, 0.48]}}
  - {name: LShoulder, type: ball, parent: Trunk,     child: LUpperArm, parent_frame: {position: [-0.19, 0, 0.42]}}
  - {name: LElbow,    type: ball, parent: LUpperArm, child: LForearm,  parent_frame: {position: [0, 0, -0.30]}}
  - {name: LWrist,    type: ball, parent: LForearm,  child: LHand,     parent_frame: {position: [0, 0, -0.27]}}
  - {name: RShoulder, type: ball, parent: Trunk,     child: RUpperArm, parent_frame: {position: [0.19, 0, 0.42]}}
  - {name: RElbow,    type: ball, parent: RUpperArm, child: RForearm,  parent_frame: {position: [0, 0, -0.30]}}
  - {name: RWrist,    type: ball, parent: RForearm,  child: RHand,     parent_frame: {position: [0, 0, -0.27]}}
