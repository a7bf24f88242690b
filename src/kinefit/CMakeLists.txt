# One folder = one layer = one static library (kinefit_<folder>), each with its own
# CMakeLists.txt. Dependencies run one way:
#   common → math → model → kinematics → {motion, synth, calibration, ik} → results → report → batch
#   io needs only common; opensim (.osim, setups, IK outputs) needs model and io.
foreach(module common math model kinematics motion io opensim synth calibration ik results report batch)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
