# File formats as plain values (sto/mot, trc, OpenSense quaternions, c3d). Needs only
# common: no knowledge of any model.
kinefit_module(io
  SOURCES lines.cc sto.cc trc.cc opensense.cc c3d.cc c3d_writer.cc force_plates.cc c3d_info.cc opensim_export.cc
  DEPS kinefit_common Eigen3::Eigen fmt::fmt)
