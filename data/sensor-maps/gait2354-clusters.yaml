# kinefit built-in sensor map "gait2354-clusters": the gait2354 markers (see gait2354.yaml)
# as one virtual combined sensor per segment — the rigid fit of the segment's markers
# (thesis 11.3) — for calibration and for tracking with combined sensors. Each cluster's
# frame is defined by its markers (origin at their centroid, 1-axis from the first marker
# to the second); its pose on the segment is unknown until calibrated (placement:
# calibrate). Layouts come from the first frame where all of a cluster's markers are seen.
kinefit_sensor_map: 1
name: gait2354-clusters
model: lower-limb
data_frame: {up: +y, forward: +x}
cluster_reference: first_complete
sensors:
  - {name: Pelvis,    segment: Pelvis,    markers: [R.ASIS, L.ASIS, V.Sacral]}
  - {name: RThigh,    segment: RThigh,    markers: [R.Thigh.Upper, R.Thigh.Front, R.Thigh.Rear]}
  - {name: LThigh,    segment: LThigh,    markers: [L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear]}
  - {name: RLowerLeg, segment: RLowerLeg, markers: [R.Shank.Upper, R.Shank.Front, R.Shank.Rear]}
  - {name: LLowerLeg, segment: LLowerLeg, markers: [L.Shank.Upper, L.Shank.Front, L.Shank.Rear]}
  - {name: RFoot,     segment: RFoot,     markers: [R.Heel, R.Toe.Tip, R.Midfoot.Sup, R.Midfoot.Lat]}
  - {name: LFoot,     segment: LFoot,     markers: [L.Heel, L.Toe.Tip, L.Midfoot.Sup, L.Midfoot.Lat]}
