find_package(Threads REQUIRED)
# `kinefit batch`: a dataset (manifest or folder) calibrated and tracked in parallel
# threads, resumably. Above report: it writes each trial's outputs and report.
kinefit_module(batch SOURCES dataset.cc batch.cc
               DEPS kinefit_report kinefit_results kinefit_opensim kinefit_calibration kinefit_motion kinefit_common
                    nlohmann_json::nlohmann_json yaml-cpp fmt::fmt Threads::Threads)
