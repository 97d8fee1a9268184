// The suite's scoreboard (make scoreboard): main() is ctol::scoreboard_main's; including the
// header gives it the source tree's scenarios/ as its default folder.
#include "ctol/scoreboard/scoreboard.hpp"
