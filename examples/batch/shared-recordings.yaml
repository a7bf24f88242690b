# `kinefit batch examples/batch/shared-recordings.yaml -o out/batch`: the public
# recordings of ../shared/data (its MANIFEST.md) as one dataset of two subjects.
# Paths are relative to `root`, which is relative to this file.
root: ../../../shared/data
model: lower-limb
subjects:
  # OpenSim's gait2354 subject: calibrated from the static trial and the walk (knee and
  # ankle centres from the epicondyle and malleolus markers), then the walk tracked.
  - name: subject01
    map: gait2354
    calibration: [gait/opensim-gait2354/subject01_static.trc, gait/opensim-gait2354/subject01_walk1.trc]
    calibrate: >-
      --landmark LKnee=L.Knee.Lat,L.Knee.Med --landmark RKnee=R.Knee.Lat,R.Knee.Med
      --landmark LAnkle=L.Ankle.Lat,L.Ankle.Med --landmark RAnkle=R.Ankle.Lat,R.Ankle.Med
      --hinge-tolerance 0.04
    trials: [gait/opensim-gait2354/subject01_walk1.trc]
  # The lower-limb functional set: one exercise per joint after the anatomical posture;
  # the knee exercises tracked with the calibrated model.
  - name: functional
    map: plugin-gait-z-down
    calibration:
      - calibration/lower-limb-functional/anatomical_posture.c3d
      - calibration/lower-limb-functional/Test_func_lhip.c3d
      - calibration/lower-limb-functional/Test_func_rhip.c3d
      - calibration/lower-limb-functional/Test_func_lknee.c3d
      - calibration/lower-limb-functional/Test_func_rknee.c3d
      - calibration/lower-limb-functional/Test_func_lankle.c3d
      - calibration/lower-limb-functional/Test_func_rankle.c3d
    trials:
      - calibration/lower-limb-functional/Test_func_lknee.c3d
      - calibration/lower-limb-functional/Test_func_rknee.c3d
