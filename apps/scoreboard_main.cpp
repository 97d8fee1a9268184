// The main() of ctol::scoreboard_main: the scoreboard program with every controller registered
// in the program that links it (the core's, and CTOL_REGISTER_CONTROLLER in its own sources).
#include "ctol/scoreboard/scoreboard.hpp"

int main(int argc, char** argv) {
  return ctol::scoreboard_main(argc, argv, ctol::detail::default_scenario_folder());
}
