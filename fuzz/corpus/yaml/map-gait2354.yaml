p# kinefit built-in sensor map "gait2354": the marker set of OpenSim's gait2354 example
# (opensim-models Pipelines/Gait2354_Simbody: subject01_static.trc, subject01_walk1.trc)
# on kinefit's lower-limb model. Every marker is a position sensor named by its label.
#
# Lab axes: OpenSim's y up, x forward (the walking direction), z to the right; turned so
# that up is kinefit's world z and forward its world y (the model's 2-axis).
#
# Positions are `approximate`: the markers' locations in subject01_simbody.osim (OpenSim's
# scaled, marker-registered model of this subject) expressed in kinefit's segment frames
# (origins: pelvis at the midpoint of the hip centres, thigh at the hip, shank at the knee,
# foot at the ankle; axes 1 right, 2 forward, 3 up, OpenSim's (z, x, y)), with OpenSim's
# default posture. Good enough to fit a first posture; calibration places them properly.
# Knee and ankle markers are only in the static trial, the toe markers may be missing in
# other trials: they are optional.
kinefit_sensor_map: 1
name: gait2354
model: lower-limb
data_frame: {up: +y, forward: +x}
sensors:
  - {marker: R.ASIS,        segment: Pelvis,    placement: approximate, position: [0.130, 0.095, 0.104]}
  - {marker: L.ASIS,        segment: Pelvis,    placement: approximate, position: [-0.132, 0.102, 0.095]}
  - {marker: V.Sacral,      segment: Pelvis,    placement: approximate, position: [0.006, -0.100, 0.108]}
  - {marker: R.Thigh.Upper, segment: RThigh,    placement: approximate, position: [0.088, 0.051, -0.220]}
  - {marker: R.Thigh.Front, segment: RThigh,    placement: approximate, position: [-0.007, 0.108, -0.282]}
  - {marker: R.Thigh.Rear,  segment: RThigh,    placement: approximate, position: [0.079, 0.040, -0.341]}
  - {marker: R.Knee.Lat,    segment: RThigh,    placement: approximate, position: [0.061, -0.001, -0.426], optional: true}
  - {marker: R.Knee.Med,    segment: RThigh,    placement: approximate, position: [-0.061, -0.002, -0.443], optional: true}
  - {marker: L.Thigh.Upper, segment: LThigh,    placement: approximate, position: [-0.093, 0.036, -0.207]}
  - {marker: L.Thigh.Front, segment: LThigh,    placement: approximate, position: [-0.018, 0.114, -0.249]}
  - {marker: L.Thigh.Rear,  segment: LThigh,    placement: approximate, position: [-0.078, 0.026, -0.316]}
  - {marker: L.Knee.Lat,    segment: LThigh,    placement: approximate, position: [-0.062, -0.001, -0.446], optional: true}
  - {marker: L.Knee.Med,    segment: LThigh,    placement: approximate, position: [0.054, 0.000, -0.445], optional: true}
  - {marker: R.Shank.Upper, segment: RLowerLeg, placement: approximate, position: [0.071, -0.023, -0.060]}
  - {marker: R.Shank.Front, segment: RLowerLeg, placement: approximate, position: [0.016, 0.052, -0.095]}
  - {marker: R.Shank.Rear,  segment: RLowerLeg, placement: approximate, position: [0.080, -0.007, -0.146]}
  - {marker: R.Ankle.Lat,   segment: RLowerLeg, placement: approximate, position: [0.055, -0.005, -0.431], optional: true}
  - {marker: R.Ankle.Med,   segment: RLowerLeg, placement: approximate, position: [-0.034, 0.003, -0.416], optional: true}
  - {marker: L.Shank.Upper, segment: LLowerLeg, placement: approximate, position: [-0.078, 0.004, -0.072]}
  - {marker: L.Shank.Front, segment: LLowerLeg, placement: approximate, position: [-0.022, 0.048, -0.122]}
  - {marker: L.Shank.Rear,  segment: LLowerLeg, placement: approximate, position: [-0.089, -0.013, -0.115]}
  - {marker: L.Ankle.Lat,   segment: LLowerLeg, placement: approximate, position: [-0.054, 0.004, -0.428], optional: true}
  - {marker: L.Ankle.Med,   segment: LLowerLeg, placement: approximate, position: [0.037, 0.008, -0.405], optional: true}
  - {marker: R.Heel,        segment: RFoot,     placement: approximate, position: [0.004, -0.075, -0.029]}
  - {marker: R.Midfoot.Sup, segment: RFoot,     placement: approximate, position: [-0.032, 0.068, -0.016]}
  - {marker: R.Midfoot.Lat, segment: RFoot,     placement: approximate, position: [0.076, 0.063, -0.036]}
  - {marker: R.Toe.Tip,     segment: RFoot,     placement: approximate, position: [0.008, 0.216, -0.044]}
  - {marker: R.Toe.Lat,     segment: RFoot,     placement: approximate, position: [0.085, 0.153, -0.058], optional: true}
  - {marker: R.Toe.Med,     segment: RFoot,     placement: approximate, position: [-0.024, 0.155, -0.045], optional: true}
  - {marker: L.Heel,        segment: LFoot,     placement: approximate, position: [-0.001, -0.077, -0.020]}
  - {marker: L.Midfoot.Sup, segment: LFoot,     placement: approximate, position: [0.025, 0.095, -0.016]}
  - {marker: L.Midfoot.Lat, segment: LFoot,     placement: approximate, position: [-0.073, 0.077, -0.016]}
  - {marker: L.Toe.Tip,     segment: LFoot,     placement: approximate, position: [-0.007, 0.207, -0.038]}
  - {marker: L.Toe.Lat,     segment: LFoot,     placement: approximate, position: [-0.084, 0.140, -0.039], optional: true}
  - {marker: L.Toe.Med,     segment: LFoot,     placement: approximate, position: [0.018, 0.157, -0.039], optional: true}
