p# kinefit built-in sensor map "opensense": the IMUs of OpenSim's OpenSense tutorial
# (walking_orientations.sto, placement_orientations.sto; columns <body>_imu of the
# Rajagopal 2015 model) as orientation sensors on kinefit's lower-limb model:
# pelvis → Pelvis, femur → thigh, tibia → lower leg, calcn → foot. torso_imu has no
# segment in the lower-limb model and is left out.
#
# Lab axes: the files hold each IMU's orientation in the IMUs' common world, which is
# z up (the upright segments' IMUs have their x-axis along +z in the standing
# placement frame) — kinefit's world already, so no data_frame. (OpenSense turns that world
# into OpenSim's y-up ground with sensor_to_opensim_rotations = −π/2 about x.)
#
# An IMU's orientation on its segment is unknown until calibrated (placement: calibrate:
# OpenSense's IMU placer does it from the standing frame). Orientation sensors alone never
# fix the model's position (thesis 5.3): tracking also needs a position sensor.
#
# The pelvis IMU's rotation is given as approximate: it is the base sensor whose heading
# calibration aligns the model with (OpenSense's base_heading_axis). In these files its
# x-axis points up and its z-axis forward (the direction the shank's upper end turns to
# when the knee flexes), so on the pelvis (axes 1 right, 2 forward, 3 up) its axes x, y, z
# are the pelvis's 3, 1, 2. The other IMUs are placed from the standing frame alone.
kinefit_sensor_map: 1
name: opensense
model: lower-limb
sensors:
  - {imu: pelvis_imu,  segment: Pelvis, placement: approximate, rotation: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]}
  - {imu: femur_r_imu, segment: RThigh}
  - {imu: tibia_r_imu, segment: RLowerLeg}
  - {imu: calcn_r_imu, segment: RFoot}
  - {imu: femur_l_imu, segment: LThigh}
  - {imu: tibia_l_imu, segment: LLowerLeg}
  - {imu: calcn_l_imu, segment: LFoot}
