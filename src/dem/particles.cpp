#include "dem/particles.hpp"

#include <cmath>

namespace millsim {

namespace {
// Inside a parallel region: v[k] = v[order[k]], gathered into `spare` by every thread for its
// static share of k (about the balls it owns in the next step), then swapped (`spare` gets the
// old values' memory, for the next array).
template <typename T>
void apply(std::vector<T>& v, std::vector<T>& spare, const std::vector<std::uint32_t>& order) {
  const std::size_t n = order.size();
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < n; ++k) spare[k] = v[order[k]];
#pragma omp single
  v.swap(spare);
}

void apply(Vec3Array& a, std::vector<double>& spare, const std::vector<std::uint32_t>& order) {
  apply(a.x, spare, order);
  apply(a.y, spare, order);
  apply(a.z, spare, order);
}
}  // namespace

void Vec3Array::permute(const std::vector<std::uint32_t>& order) {
  std::vector<double> spare(order.size());
#pragma omp parallel
  apply(*this, spare, order);
}

void Particles::add(const Vec3& x, double r, double density) {
  const double m = density * 4.0 / 3.0 * M_PI * r * r * r;
  position.push_back(x);
  velocity.push_back({});
  angular_velocity.push_back({});
  force.push_back({});
  torque.push_back({});
  radius.push_back(r);
  mass.push_back(m);
  inverse_mass.push_back(1.0 / m);
  inverse_inertia.push_back(1.0 / (0.4 * m * r * r));  // solid sphere, I = 2/5 m r^2
  id.push_back(static_cast<std::int64_t>(id.size()));
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
  // One spare array at a time (the peak is one array more, as a copy would be), the arrays'
  // memory passed round from one to the next.
  std::vector<double> spare(order.size());
  std::vector<std::int64_t> spare_id;
  const bool fluid = !fluid_force.empty();
#pragma omp parallel
  {
    apply(position, spare, order);
    apply(velocity, spare, order);
    apply(angular_velocity, spare, order);
    apply(force, spare, order);
    apply(torque, spare, order);
    apply(radius, spare, order);
    apply(mass, spare, order);
    apply(inverse_mass, spare, order);
    apply(inverse_inertia, spare, order);
    if (fluid) apply(fluid_force, spare, order);
#pragma omp single
    {
      std::vector<double>().swap(spare);
      spare_id.resize(order.size());
    }
    apply(id, spare_id, order);
  }
}

double Particles::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < size(); ++i)
    e += 0.5 * mass[i] * norm2(velocity[i]) + 0.5 * norm2(angular_velocity[i]) / inverse_inertia[i];
  return e;
}

}  // namespace millsim
