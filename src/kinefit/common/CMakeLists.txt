kinefit_module(common SOURCES error.cc files.cc file_id.cc output_set.cc text.cc DEPS nlohmann_json::nlohmann_json fmt::fmt)
