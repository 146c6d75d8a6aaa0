// cfddem: MPI-parallel CFD-DEM for gas-solid fluidized beds with heat transfer.
#include "cfddem/app/cli.hpp"

int main(int argc, char** argv) { return cfddem::app::main(argc, argv); }
