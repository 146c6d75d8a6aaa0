#include "cfddem/diag/ranks.hpp"

#include <cstdio>

#include "cfddem/core/error.hpp"

namespace cfddem::diag {

void write_rank_table(MPI_Comm comm, const std::string& path, const std::vector<std::string>& names,
                      const std::vector<double>& values) {
  if (names.size() != values.size()) throw Error("rank table: as many values as columns are needed");
  int rank = 0, size = 1;
  CFD_MPI(MPI_Comm_rank(comm, &rank));
  CFD_MPI(MPI_Comm_size(comm, &size));
  const int n = static_cast<int>(values.size());
  std::vector<double> all(rank == 0 ? static_cast<size_t>(n) * static_cast<size_t>(size) : 0);
  CFD_MPI(MPI_Gather(values.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, 0, comm));
  int ok = 1;
  if (rank == 0) {
    const std::string tmp = path + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) {
      ok = 0;
    } else {
      std::fputs("rank", f);
      for (const auto& c : names) std::fprintf(f, ",%s", c.c_str());
      std::fputc('\n', f);
      for (int r = 0; r < size; ++r) {
        std::fprintf(f, "%d", r);
        for (int k = 0; k < n; ++k) std::fprintf(f, ",%.9g", all[static_cast<size_t>(r) * n + k]);
        std::fputc('\n', f);
      }
      ok = std::fclose(f) == 0 && std::rename(tmp.c_str(), path.c_str()) == 0;
    }
  }
  CFD_MPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm));
  if (!ok) throw Error("cannot write " + path);
}

}  // namespace cfddem::diag
