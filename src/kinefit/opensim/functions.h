// Internal: OpenSim function elements (Constant, LinearFunction, PolynomialFunction,
// SimmSpline, NaturalCubicSpline, PiecewiseLinearFunction, MultiplierFunction) read into
// kinefit Functions. Not part of the public API.
#pragma once

#include <optional>

#include "kinefit/model/function.h"
#include "kinefit/opensim/xml.h"

namespace kinefit::opensim::internal {

// Reads one function element (e.g. <SimmSpline>). Any other type is an InputError naming
// it and its line.
Function ReadFunction(const XmlFile& xml, const pugi::xml_node& element);

// The function element a property holds, with or without OpenSim's <function> wrapper:
// `holder`'s <function> child's element, else its first child element not named in
// `other_properties` (older files write the function bare). Empty node: none.
pugi::xml_node FunctionElement(const pugi::xml_node& holder, std::initializer_list<std::string_view> other_properties);

}  // namespace kinefit::opensim::internal
