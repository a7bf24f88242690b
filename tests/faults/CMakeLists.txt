# The fault-injection suite (docs/reliability.md): runs the built kinefit binary, so build
# the `kinefit` target first; the YAML type-confusion cases call the parsers directly.
kinefit_test(faults_test SOURCES faults_test.cc yaml_faults_test.cc mistakes_test.cc
             DEPS kinefit_results kinefit_ik kinefit_motion kinefit_model kinefit_common nlohmann_json::nlohmann_json)
add_dependencies(faults_test kinefit)
