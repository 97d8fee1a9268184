// The main() of ctol::scoreboard_main: the scoreboard program with every controller registered
// in the program that links it (the core's, and those its own sources register with CTOL_REGISTER).
#include "ctol/scoreboard/scoreboard.hpp"

int main(int argc, char** argv) {
  return ctol::scoreboard_main(argc, argv, ctol::detail::default_scenario_folder());
}
