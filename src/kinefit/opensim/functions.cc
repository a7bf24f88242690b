#include "kinefit/opensim/functions.h"

#include <algorithm>
#include <string>

#include "kinefit/common/error.h"

namespace kinefit::opensim::internal {

namespace {

constexpr const char* kSupported =
    "Constant, LinearFunction, PolynomialFunction, SimmSpline, NaturalCubicSpline, PiecewiseLinearFunction, "
    "MultiplierFunction";

std::vector<double> Required(const XmlFile& xml, const pugi::xml_node& f, const char* property) {
  pugi::xml_node n = f.child(property);
  if (!n) xml.Fail(f, std::string("<") + f.name() + "> has no <" + property + ">; expected one");
  return xml.Numbers(n);
}

Function Build(const XmlFile& xml, const pugi::xml_node& f) {
  const std::string_view kind = f.name();
  if (kind == "Constant") return Function::Constant(xml.Number(f.child("value") ? f.child("value") : f));
  if (kind == "LinearFunction") {
    const auto c = Required(xml, f, "coefficients");
    if (c.size() != 2) xml.Fail(f, "<LinearFunction>: expected 2 coefficients (slope intercept), found " +
                                       std::to_string(c.size()));
    return Function::Linear({c[0]}, c[1]);
  }
  if (kind == "PolynomialFunction") return Function::Polynomial(Required(xml, f, "coefficients"));
  if (kind == "SimmSpline" || kind == "NaturalCubicSpline") {
    return Function::NaturalCubicSpline(Required(xml, f, "x"), Required(xml, f, "y"));
  }
  if (kind == "PiecewiseLinearFunction") {
    return Function::PiecewiseLinear(Required(xml, f, "x"), Required(xml, f, "y"));
  }
  if (kind == "MultiplierFunction") {
    pugi::xml_node inner = FunctionElement(f, {"scale"});
    if (!inner) xml.Fail(f, "<MultiplierFunction> holds no function; expected one inside <function>");
    const double scale = xml.NumberOf(f, "scale").value_or(1.0);
    Function inner_function = ReadFunction(xml, inner);
    // A scaled constant (the Scale tool writes them on fixed axes) is a constant.
    if (inner_function.IsConstant()) return Function::Constant(scale * inner_function.coefficients()[0]);
    return Function::Multiplier(scale, std::move(inner_function));
  }
  xml.Fail(f, "function type <" + std::string(kind) + "> is not supported; kinefit reads " + kSupported +
                  " (refit it as a SimmSpline through its values)");
}

}  // namespace

Function ReadFunction(const XmlFile& xml, const pugi::xml_node& element) {
  try {
    return Build(xml, element);
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(xml.file() + ":", 0) == 0) throw;  // already located
    xml.Fail(element, "<" + std::string(element.name()) + ">: " + what);
  }
}

pugi::xml_node FunctionElement(const pugi::xml_node& holder, std::initializer_list<std::string_view> other_properties) {
  if (pugi::xml_node wrapper = holder.child("function")) return wrapper.find_child([](const pugi::xml_node& n) {
      return n.type() == pugi::node_element;
    });
  for (pugi::xml_node child : holder.children()) {
    if (child.type() != pugi::node_element) continue;
    const std::string_view tag = child.name();
    if (std::find(other_properties.begin(), other_properties.end(), tag) == other_properties.end()) return child;
  }
  return {};
}

}  // namespace kinefit::opensim::internal
