#include "cfddem/app/cli.hpp"

#include <petscsys.h>

#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cfddem/app/simulation.hpp"
#include "cfddem/core/log.hpp"

namespace cfddem::app {

namespace {

const char* kUsage =
    "usage: mpirun -np N cfddem [options] case.yaml [PETSc options]\n"
    "\n"
    "  case.yaml          run the case (see docs/case-format.md)\n"
    "  --check case.yaml  validate the case and print it fully resolved (defaults, units); no run\n"
    "  --schema           print the case-format reference (Markdown, as in docs/case-format.md)\n"
    "  --version          print the version\n"
    "  --help             print this help\n"
    "\n"
    "PETSc options (e.g. -log_view, -ksp_monitor, -pc_type hypre) may follow on the command line or be given\n"
    "in the case's petsc: section; the command line wins. Results go to output.directory (default out/):\n"
    "fields_*.h5 + fields.xdmf (ParaView), monitors.csv; see docs/output.md.\n";

// Rank 0 reads the file; every rank parses the same text, so every rank raises the same InputError.
std::string read_text(MPI_Comm comm, const std::string& path) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string text;
  int ok = 1;
  if (rank == 0) {
    std::ifstream in(path);
    if (!in) ok = 0;
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (!ok) throw InputError(path + ": cannot open the case file");
  int len = static_cast<int>(text.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  text.resize(static_cast<size_t>(len));
  MPI_Bcast(text.data(), len, MPI_CHAR, 0, comm);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  std::string case_path;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      if (rank == 0) std::cout << kUsage;
      MPI_Finalize();
      return 0;
    }
    if (a == "--version") {
      if (rank == 0) std::cout << "cfddem " << CFDDEM_VERSION << " (PETSc " << PETSC_VERSION_MAJOR << "."
                               << PETSC_VERSION_MINOR << "." << PETSC_VERSION_SUBMINOR << ")\n";
      MPI_Finalize();
      return 0;
    }
    if (a == "--schema") {
      if (rank == 0) std::cout << config::schema_markdown();
      MPI_Finalize();
      return 0;
    }
    if (a == "--check") { check = true; continue; }
    if (a.size() > 0 && a[0] != '-' && case_path.empty()) { case_path = a; continue; }
  }
  if (case_path.empty()) {
    if (rank == 0) std::cerr << "cfddem: no case file given\n\n" << kUsage;
    MPI_Finalize();
    return 1;
  }
  config::CaseConfig cfg;
  try {
    cfg = config::parse_case(read_text(MPI_COMM_WORLD, case_path), case_path);
  } catch (const InputError& e) {
    if (rank == 0) std::cerr << "cfddem: error: " << e.what() << "\n";
    MPI_Finalize();
    return 1;
  }
  if (check) {
    if (rank == 0) std::cout << config::resolved_text(cfg);
    MPI_Finalize();
    return 0;
  }
  // Case options go in before PetscInitialize, which then inserts the command line over them.
  for (auto& [k, v] : cfg.petsc) {
    std::string key = k[0] == '-' ? k : "-" + k;
    PetscOptionsSetValue(nullptr, key.c_str(), v.empty() ? nullptr : v.c_str());
  }
  if (PetscInitialize(&argc, &argv, nullptr, nullptr)) {
    MPI_Finalize();
    return 1;
  }
  return_freed_memory();
  int code = 0;
  try {
    Simulation sim(PETSC_COMM_WORLD, cfg);
    sim.run();
  } catch (const InputError& e) {  // raised collectively
    if (rank == 0) std::cerr << "cfddem: error: " << e.what() << "\n";
    code = 1;
  } catch (const BreakdownError& e) {  // raised collectively
    if (rank == 0) std::cerr << "cfddem: the run broke down: " << e.what() << "\n"
                             << "  the last good snapshot is in " << cfg.output.directory << "/\n";
    code = 3;
  } catch (const std::exception& e) {  // one rank alone: end all ranks
    std::cerr << "cfddem: rank " << rank << ": " << e.what() << "\n";
    std::cerr.flush();
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  PetscFinalize();
  MPI_Finalize();
  return code;
}

}  // namespace cfddem::app
