// Enum names from one table each (foundation/enum_names.hpp): every value has its name, every
// name gives its value back, and an unknown name is refused with the known ones as data.
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/foundation/enum_names.hpp"
#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/turbulence.hpp"

using namespace ctol;

namespace {

enum class Colour { red, green, blue };
constexpr EnumNames<Colour, 3> kColourNames{{
    {Colour::red, "red"},
    {Colour::green, "green"},
    {Colour::blue, "blue"},
}};

// Each of the `count` values (0 .. count-1) of Enum named, and its name read back to it.
template <class Enum, class ToString, class FromString>
std::vector<std::string> round_trip(int count, ToString to_string, FromString from_string) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    const auto value = static_cast<Enum>(i);
    const std::string name = to_string(value);
    CHECK(name != "unknown");
    CHECK(from_string(name) == value);
    names.push_back(name);
  }
  return names;
}

}  // namespace

TEST_CASE("enum names: a table names its values and reads its names", "[enum_names]") {
  STATIC_REQUIRE(enum_name(kColourNames, Colour::green) == std::string_view("green"));
  CHECK(enum_from_name(kColourNames, "blue", "colour") == Colour::blue);
  CHECK(enum_values(kColourNames) == std::vector<Colour>{Colour::red, Colour::green, Colour::blue});
  CHECK(enum_name(kColourNames, static_cast<Colour>(7)) == std::string("unknown"));
}

TEST_CASE("enum names: an unknown name is refused with the known ones as data", "[enum_names]") {
  try {
    enum_from_name(kColourNames, "Red", "colour");
    FAIL("no error for an unknown name");
  } catch (const UnknownNameError& e) {
    CHECK(e.kind() == "colour");
    CHECK(e.name() == "Red");
    CHECK(e.known() == std::vector<std::string>{"red", "green", "blue"});
    CHECK(std::string(e.what()) == "unknown colour 'Red' (known: red, green, blue)");
  }
  CHECK_THROWS_AS(enum_from_name(kColourNames, "", "colour"), InputError);
}

TEST_CASE("enum names: the suite's tables hold every value of their enums", "[enum_names]") {
  const auto intensity = [](std::string_view n) { return turbulence_intensity_from_string(n); };
  const auto intensity_name = [](TurbulenceIntensity v) { return to_string(v); };
  CHECK(round_trip<TurbulenceIntensity>(4, intensity_name, intensity) ==
        std::vector<std::string>{"none", "light", "moderate", "severe"});
  const auto mode = [](std::string_view n) { return actuator_mode_from_string(n); };
  const auto mode_name = [](ActuatorMode v) { return to_string(v); };
  CHECK(round_trip<ActuatorMode>(2, mode_name, mode) ==
        std::vector<std::string>{"ideal", "limited"});
  const auto inversion = [](std::string_view n) { return inversion_method_from_string(n); };
  const auto inversion_name = [](InversionMethod v) { return to_string(v); };
  CHECK(round_trip<InversionMethod>(3, inversion_name, inversion) == inversion_method_names());
  CHECK_THROWS_WITH(actuator_mode_from_string("rate_limited"),
                    "unknown actuator mode 'rate_limited' (known: ideal, limited)");
}
