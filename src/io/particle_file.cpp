#include "cfddem/io/particle_file.hpp"

#include <petscviewerhdf5.h>

#include <filesystem>

#include "cfddem/core/log.hpp"
#include "cfddem/io/snapshot.hpp"

namespace cfddem::io {

namespace {

void put(PetscViewer v, MPI_Comm comm, const char* name, int bs, PetscInt n, const Real* data) {
  Vec x;
  CFD_PETSC(VecCreateMPIWithArray(comm, bs, bs * n, PETSC_DETERMINE, n ? data : nullptr, &x));
  CFD_PETSC(PetscObjectSetName(reinterpret_cast<PetscObject>(x), name));
  CFD_PETSC(VecView(x, v));
  CFD_PETSC(VecDestroy(&x));
}

// Reads rows [first, first + n) of dataset /particles/<name> (bs columns) on this rank.
std::vector<Real> get(PetscViewer v, MPI_Comm comm, const char* name, int bs, PetscInt n) {
  Vec x;
  CFD_PETSC(VecCreate(comm, &x));
  CFD_PETSC(VecSetSizes(x, bs * n, PETSC_DETERMINE));
  CFD_PETSC(VecSetBlockSize(x, bs));
  CFD_PETSC(VecSetType(x, VECMPI));
  CFD_PETSC(PetscObjectSetName(reinterpret_cast<PetscObject>(x), name));
  CFD_PETSC(VecLoad(x, v));
  const PetscScalar* a;
  CFD_PETSC(VecGetArrayRead(x, &a));
  std::vector<Real> out(a, a + bs * n);
  CFD_PETSC(VecRestoreArrayRead(x, &a));
  CFD_PETSC(VecDestroy(&x));
  return out;
}

}  // namespace

long long write_particles(PetscViewer v, MPI_Comm comm, const dem::DemSolver& dem, bool with_contacts) {
  const auto& p = dem.particles();
  const PetscInt n = static_cast<PetscInt>(p.n_owned());
  long long total = n;
  CFD_MPI(MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_LONG_LONG, MPI_SUM, comm));
  if (total == 0) return 0;
  CFD_PETSC(PetscViewerHDF5PushGroup(v, "/particles"));
  auto vec3 = [](const std::vector<Vec3>& a) { return a.empty() ? nullptr : a[0].data(); };
  std::vector<Real> ids(p.id.begin(), p.id.begin() + n);
  put(v, comm, "id", 1, n, ids.data());
  put(v, comm, "position", 3, n, vec3(p.x));
  put(v, comm, "velocity", 3, n, vec3(p.v));
  put(v, comm, "omega", 3, n, vec3(p.w));
  put(v, comm, "diameter", 1, n, p.d.data());
  put(v, comm, "mass", 1, n, p.m.data());
  if (p.thermal()) {
    put(v, comm, "temperature", 1, n, p.T.data());
    put(v, comm, "heat_capacity", 1, n, p.cp.data());
  }
  long long m_total = 0;
  if (with_contacts) {
    const particles::ContactMemos memos = dem.memos();
    std::vector<Real> count(n), rows;
    for (PetscInt i = 0; i < n; ++i) {
      count[i] = memos.start[i + 1] - memos.start[i];
      for (auto k = memos.start[i]; k < memos.start[i + 1]; ++k) {
        rows.push_back(static_cast<Real>(memos.e[k].partner));
        for (int c = 0; c < 3; ++c) rows.push_back(memos.e[k].spring[c]);
      }
    }
    put(v, comm, "contact_count", 1, n, count.data());
    m_total = static_cast<long long>(rows.size() / 4);
    CFD_MPI(MPI_Allreduce(MPI_IN_PLACE, &m_total, 1, MPI_LONG_LONG, MPI_SUM, comm));
    if (m_total > 0) put(v, comm, "contacts", 4, static_cast<PetscInt>(rows.size() / 4), rows.data());
  }
  CFD_PETSC(PetscViewerHDF5PopGroup(v));
  const PetscInt has_contacts = with_contacts ? 1 : 0, mt = static_cast<PetscInt>(m_total);
  const double count_d = static_cast<double>(total);
  CFD_PETSC(PetscViewerHDF5WriteAttribute(v, "/particles", "count", PETSC_DOUBLE, &count_d));
  CFD_PETSC(PetscViewerHDF5WriteAttribute(v, "/particles", "has_contacts", PETSC_INT, &has_contacts));
  CFD_PETSC(PetscViewerHDF5WriteAttribute(v, "/particles", "contacts_total", PETSC_INT, &mt));
  return total;
}

void write_particle_checkpoint(MPI_Comm comm, const std::string& path, dem::DemSolver& dem, Real t, Int step) {
  dem.refresh();
  const std::string tmp = path + ".tmp";
  PetscViewer v;
  CFD_PETSC(PetscViewerHDF5Open(comm, tmp.c_str(), FILE_MODE_WRITE, &v));
  write_particles(v, comm, dem, true);
  double time = t;
  PetscInt st = step;
  CFD_PETSC(PetscViewerHDF5WriteAttribute(v, "/", "time", PETSC_DOUBLE, &time));
  CFD_PETSC(PetscViewerHDF5WriteAttribute(v, "/", "step", PETSC_INT, &st));
  CFD_PETSC(PetscViewerDestroy(&v));
  commit_file(comm, tmp, path);
}

long long read_particles(MPI_Comm comm, const std::string& path, const std::string& key, dem::DemSolver& dem) {
  int ok = std::filesystem::exists(path) ? 1 : 0;
  CFD_MPI(MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, comm));
  if (!ok) throw InputError(key + ": particle file '" + path + "' does not exist");
  PetscViewer v;
  CFD_PETSC(PetscViewerHDF5Open(comm, path.c_str(), FILE_MODE_READ, &v));
  PetscBool has;
  CFD_PETSC(PetscViewerHDF5HasAttribute(v, "/particles", "count", &has));
  if (!has) {
    PetscViewerDestroy(&v);
    throw InputError(key + ": '" + path + "' has no /particles group written by cfddem (a snapshot or a checkpoint)");
  }
  double count_d = 0;
  PetscInt has_contacts = 0, m_total = 0;
  CFD_PETSC(PetscViewerHDF5ReadAttribute(v, "/particles", "count", PETSC_DOUBLE, nullptr, &count_d));
  CFD_PETSC(PetscViewerHDF5ReadAttribute(v, "/particles", "has_contacts", PETSC_INT, nullptr, &has_contacts));
  CFD_PETSC(PetscViewerHDF5ReadAttribute(v, "/particles", "contacts_total", PETSC_INT, nullptr, &m_total));
  const long long total = static_cast<long long>(count_d);
  int rank, size;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const PetscInt n = static_cast<PetscInt>(total / size + (rank < total % size ? 1 : 0));
  CFD_PETSC(PetscViewerHDF5PushGroup(v, "/particles"));
  // One dataset at a time, straight into the store (the peak is one dataset's Vec, not the whole file).
  auto& p = dem.particles();
  const size_t first = p.n_owned();
  p.resize(first + n);
  p.set_n_owned(first + n);
  auto load = [&](const char* name, int bs, auto&& put) {
    const std::vector<Real> a = get(v, comm, name, bs, n);
    for (PetscInt i = 0; i < n; ++i) put(first + i, &a[static_cast<size_t>(bs) * i]);
  };
  load("id", 1, [&](size_t i, const Real* a) { p.id[i] = static_cast<particles::Id>(a[0]); });
  load("position", 3, [&](size_t i, const Real* a) { p.x[i] = {a[0], a[1], a[2]}; });
  load("velocity", 3, [&](size_t i, const Real* a) { p.v[i] = {a[0], a[1], a[2]}; });
  load("omega", 3, [&](size_t i, const Real* a) { p.w[i] = {a[0], a[1], a[2]}; });
  load("diameter", 1, [&](size_t i, const Real* a) { p.d[i] = a[0]; });
  load("mass", 1, [&](size_t i, const Real* a) { p.m[i] = a[0]; });
  if (p.thermal()) {
    load("temperature", 1, [&](size_t i, const Real* a) { p.T[i] = a[0]; });
    load("heat_capacity", 1, [&](size_t i, const Real* a) { p.cp[i] = a[0]; });
  }
  particles::ContactMemos memos;
  memos.start.assign(first + 1, 0);  // particles already present carry no history
  if (has_contacts) {
    const auto count = get(v, comm, "contact_count", 1, n);
    long long mine = 0;
    for (auto c : count) mine += static_cast<long long>(c);
    std::vector<Real> rows;
    if (m_total > 0) rows = get(v, comm, "contacts", 4, static_cast<PetscInt>(mine));
    memos.e.reserve(static_cast<size_t>(mine));
    size_t k = 0;
    for (PetscInt i = 0; i < n; ++i) {
      for (long long c = 0; c < static_cast<long long>(count[i]); ++c, k += 4)
        memos.e.push_back({static_cast<particles::Id>(rows[k]), {rows[k + 1], rows[k + 2], rows[k + 3]}});
      memos.start.push_back(static_cast<std::uint32_t>(memos.e.size()));
    }
  } else {
    memos.start.resize(first + n + 1, 0);
  }
  CFD_PETSC(PetscViewerHDF5PopGroup(v));
  CFD_PETSC(PetscViewerDestroy(&v));
  dem.set_memos(std::move(memos));
  return total;
}

}  // namespace cfddem::io
