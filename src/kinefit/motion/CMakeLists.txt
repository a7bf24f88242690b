kinefit_module(motion SOURCES measurements.cc lab_files.cc measurement_blocks.cc sensor_map.cc filter.cc gait_events.cc map_sensors.cc
               DEPS kinefit_math kinefit_common kinefit_io kinefit_model yaml-cpp fmt::fmt)
