kinefit_test(motion_test SOURCES measurements_test.cc filter_test.cc DEPS kinefit_motion)
# Lab files, sensor maps, `kinefit convert` and `kinefit ik --map` (the CLI tests run the
# built kinefit binary, so build the `kinefit` target first).
kinefit_test(lab_files_test SOURCES lab_files_test.cc sensor_map_test.cc cli_test.cc opensim_convert_test.cc
             DEPS kinefit_motion kinefit_io kinefit_kinematics kinefit_model nlohmann_json::nlohmann_json)
add_dependencies(lab_files_test kinefit)
# Gait events and cycles (detection on constructed tracks and on the walking model).
kinefit_test(gait_events_test SOURCES gait_events_test.cc DEPS kinefit_motion kinefit_synth kinefit_kinematics kinefit_model)
