// Private to the sweep engines (not installed): what the threaded engine (sweep_run.cpp) and the
// MPI engine (sweep_mpi.cpp) share.
#pragma once

#include "ctol/sweep/sweep_run.hpp"
#include "ctol/sweep/sweep_study.hpp"
#include "partial_file.hpp"
#include "progress_line.hpp"
