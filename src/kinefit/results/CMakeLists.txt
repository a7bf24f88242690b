# What a tracking run writes and reads besides the measurements: output files and the
# weights file. Above ik, so that the solvers never touch files.
kinefit_module(results SOURCES outputs.cc sinks.cc weights_file.cc tracking_setup.cc
               DEPS kinefit_ik kinefit_io kinefit_common nlohmann_json::nlohmann_json yaml-cpp fmt::fmt)
