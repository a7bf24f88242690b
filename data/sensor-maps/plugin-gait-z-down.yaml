# kinefit built-in sensor map "plugin-gait-z-down": the "plugin-gait" map for files whose
# lab z-axis points down, such as ../shared/data/calibration/lower-limb-functional/
# (biobuddy's lower-limb calibration set: its files were rotated by π about the lab's
# y-axis, (x, y, z) → (−x, y, −z)). The same markers, segments and approximate positions
# as "plugin-gait" (keep the two in step); only data_frame differs: the rotation below
# undoes π about y exactly. (A z-down lab turned by another heading needs nothing else:
# calibration and IK do not depend on the heading.)
#
# Plug-in-Gait lower-body markers: pelvis LASI/RASI with LPSI/RPSI or SACR; THI and KNE on
# each thigh, TIB and ANK on each shank, HEE and TOE on each foot. The extra thigh, shank
# and foot markers of extended setups (LTHIB/LTHID, LKNEM, LTIBF/LTIBD, LANKM, LNAV, LTOE5)
# are optional and placed by calibration; with them every segment carries ≥ 3 markers.
kinefit_sensor_map: 1
name: plugin-gait-z-down
model: lower-limb
data_frame: {rotation: [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]}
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
