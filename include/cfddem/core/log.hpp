// Output on rank 0 of a communicator, and wall-clock helpers.
#pragma once
#include <mpi.h>
#include <string>

namespace cfddem {

// Prints on rank 0 of comm only (collective in the sense that all ranks may call it).
void log0(MPI_Comm comm, const std::string& text);
// printf-style convenience.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
double wall_time();
// Peak resident memory of this process [bytes].
double peak_rss_bytes();

}  // namespace cfddem
