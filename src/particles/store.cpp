#include "cfddem/particles/store.hpp"

#include <cmath>
#include <stdexcept>

namespace cfddem::particles {

void ParticleStore::add_owned(Id pid, const Vec3& pos, const Vec3& vel, Real diameter, Real density, Real temp,
                              Real heat_capacity) {
  if (n_ghost() != 0) throw std::logic_error("ParticleStore::add_owned with ghosts present");
  id.push_back(pid);
  x.push_back(pos);
  v.push_back(vel);
  w.push_back({0, 0, 0});
  d.push_back(diameter);
  m.push_back(sphere_mass(density, diameter));
  f.push_back({0, 0, 0});
  tq.push_back({0, 0, 0});
  if (thermal_) {
    T.push_back(temp);
    cp.push_back(heat_capacity);
  }
  if (coupled_) {
    fe.push_back({0, 0, 0});
    fn.push_back({0, 0, 0});
  }
  n_owned_ = id.size();
}

void ParticleStore::reserve(size_t n) {
  id.reserve(n);
  x.reserve(n);
  v.reserve(n);
  w.reserve(n);
  d.reserve(n);
  m.reserve(n);
  f.reserve(n);
  tq.reserve(n);
  if (thermal_) {
    T.reserve(n);
    cp.reserve(n);
  }
  if (coupled_) {
    fe.reserve(n);
    fn.reserve(n);
  }
}

void ParticleStore::resize(size_t n) {
  id.resize(n);
  x.resize(n);
  v.resize(n);
  w.resize(n);
  d.resize(n);
  m.resize(n);
  f.resize(n);
  tq.resize(n);
  if (thermal_) {
    T.resize(n);
    cp.resize(n);
  }
  if (coupled_) {
    fe.resize(n);
    fn.resize(n);
  }
  if (n_owned_ > n) n_owned_ = n;
}

void ParticleStore::move(size_t src, size_t dst) {
  id[dst] = id[src];
  x[dst] = x[src];
  v[dst] = v[src];
  w[dst] = w[src];
  d[dst] = d[src];
  m[dst] = m[src];
  f[dst] = f[src];
  tq[dst] = tq[src];
  if (thermal_) {
    T[dst] = T[src];
    cp[dst] = cp[src];
  }
  if (coupled_) {
    fe[dst] = fe[src];
    fn[dst] = fn[src];
  }
}

void ParticleStore::permute_owned(const std::vector<std::uint32_t>& order) {
  if (order.size() != n_owned_) throw std::logic_error("ParticleStore::permute_owned");
  auto apply = [&](auto& a) {
    if (a.empty()) return;
    std::vector<typename std::decay_t<decltype(a)>::value_type> old(a.begin(), a.begin() + n_owned_);
    for (size_t k = 0; k < order.size(); ++k) a[k] = old[order[k]];
  };
  apply(id);
  apply(x);
  apply(v);
  apply(w);
  apply(d);
  apply(m);
  apply(f);
  apply(tq);
  apply(T);
  apply(cp);
  apply(fe);
  apply(fn);
}

size_t ParticleStore::bytes() const {
  size_t b = id.capacity() * sizeof(Id) + (x.capacity() + v.capacity() + w.capacity() + f.capacity() +
                                           tq.capacity() + fe.capacity() + fn.capacity()) * sizeof(Vec3) +
             (d.capacity() + m.capacity() + T.capacity() + cp.capacity()) * sizeof(Real);
  return b;
}

void compact_owned(ParticleStore& p, ContactMemos& memos, const std::vector<char>& keep) {
  const size_t n = p.n_owned();
  ContactMemos kept;
  size_t dst = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    if (dst != i) p.move(i, dst);
    for (auto k = memos.start[i]; k < memos.start[i + 1]; ++k) kept.e.push_back(memos.e[k]);
    kept.start.push_back(static_cast<std::uint32_t>(kept.e.size()));
    ++dst;
  }
  p.resize(dst);
  p.set_n_owned(dst);
  memos = std::move(kept);
}

}  // namespace cfddem::particles
