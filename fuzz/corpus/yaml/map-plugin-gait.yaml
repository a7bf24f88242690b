p# kinefit built-in sensor map "plugin-gait": Vicon's Plug-in-Gait lower-body markers on
# kinefit's lower-limb model. Every marker is a position sensor named by its label
# (labels with a Vicon subject prefix, "Subject:LASI", match too).
#
# Pelvis LASI/RASI with LPSI/RPSI or SACR; on each side THI (thigh wand) and KNE (lateral
# epicondyle) on the thigh, TIB (shank wand) and ANK (lateral malleolus) on the shank,
# HEE (calcaneus) and TOE (2nd metatarsal head) on the foot. Two markers per limb segment:
# with the joint centre they fix it (thesis 5.3), but the knee's and ankle's long-axis
# rotations rest on the wand markers.
#
# Positions are `approximate`: typical adult marker sites expressed in the frames of the
# generic lower-limb model (axes 1 right, 2 forward, 3 up; thigh origin at the hip, shank
# at the knee, foot at the ankle), enough to fit a first posture; calibration places them.
# Extra markers some labs add (medial knee and ankle, more thigh/shank markers, navicular,
# 5th metatarsal; e.g. the lower-limb-functional calibration set) are optional and have no
# position (placement: calibrate, the default): calibration places them.
#
# Lab axes: z up (Vicon's default). Files recorded with z down (such as the
# lower-limb-functional set, rotated by π about y) need a copy of this map with
# data_frame: {up: -z}.
kinefit_sensor_map: 1
name: plugin-gait
model: lower-limb
data_frame: {up: +z}
sensors:
  - {marker: LASI, segment: Pelvis,    placement: approximate, position: [-0.120, 0.070, 0.090]}
  - {marker: RASI, segment: Pelvis,    placement: approximate, position: [0.120, 0.070, 0.090]}
  - {marker: LPSI, segment: Pelvis,    placement: approximate, position: [-0.045, -0.100, 0.110], optional: true}
  - {marker: RPSI, segment: Pelvis,    placement: approximate, position: [0.045, -0.100, 0.110], optional: true}
  - {marker: SACR, segment: Pelvis,    placement: approximate, position: [0.000, -0.105, 0.110], optional: true}
  - {marker: LTHI, segment: LThigh,    placement: approximate, position: [-0.080, 0.000, -0.250]}
  - {marker: LKNE, segment: LThigh,    placement: approximate, position: [-0.050, 0.000, -0.410]}
  - {marker: RTHI, segment: RThigh,    placement: approximate, position: [0.080, 0.000, -0.250]}
  - {marker: RKNE, segment: RThigh,    placement: approximate, position: [0.050, 0.000, -0.410]}
  - {marker: LTIB, segment: LLowerLeg, placement: approximate, position: [-0.060, 0.000, -0.200]}
  - {marker: LANK, segment: LLowerLeg, placement: approximate, position: [-0.040, 0.000, -0.343]}
  - {marker: RTIB, segment: RLowerLeg, placement: approximate, position: [0.060, 0.000, -0.200]}
  - {marker: RANK, segment: RLowerLeg, placement: approximate, position: [0.040, 0.000, -0.343]}
  - {marker: LHEE, segment: LFoot,     placement: approximate, position: [0.000, -0.060, -0.045]}
  - {marker: LTOE, segment: LFoot,     placement: approximate, position: [0.000, 0.140, -0.045]}
  - {marker: RHEE, segment: RFoot,     placement: approximate, position: [0.000, -0.060, -0.045]}
  - {marker: RTOE, segment: RFoot,     placement: approximate, position: [0.000, 0.140, -0.045]}
  # Extra markers of extended Plug-in-Gait setups: placed by calibration.
  - {marker: LTHIB, segment: LThigh,    optional: true}
  - {marker: LTHID, segment: LThigh,    optional: true}
  - {marker: LKNEM, segment: LThigh,    optional: true}
  - {marker: RTHIB, segment: RThigh,    optional: true}
  - {marker: RTHID, segment: RThigh,    optional: true}
  - {marker: RKNEM, segment: RThigh,    optional: true}
  - {marker: LTIBF, segment: LLowerLeg, optional: true}
  - {marker: LTIBD, segment: LLowerLeg, optional: true}
  - {marker: LANKM, segment: LLowerLeg, optional: true}
  - {marker: RTIBF, segment: RLowerLeg, optional: true}
  - {marker: RTIBD, segment: RLowerLeg, optional: true}
  - {marker: RANKM, segment: RLowerLeg, optional: true}
  - {marker: LNAV,  segment: LFoot,     optional: true}
  - {marker: LTOE5, segment: LFoot,     optional: true}
  - {marker: RNAV,  segment: RFoot,     optional: true}
  - {marker: RTOE5, segment: RFoot,     optional: true}
