#include "ctol/falsification/falsification_problem.hpp"
