// contact_force one contact of a batch at a time: the reference the vector kernel's batches
// (pair_kernel.cpp) match to the bit, and the path where simulation.vector_pass is off. Here
// rather than in the wall pass, so that the pass is compiled once per rolling and cohesion
// model and not once per combination of all four slots.
#include <variant>

#include "hopperdem/contact/pair_kernel.hpp"

namespace hopperdem {

template <int D>
void scalar_contact_batch(ContactBatch<D>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters) {
  std::visit(
      [&]<class Law, class Tangential, class Rolling, class Cohesion>(const Law& l, const Tangential& t, const Rolling& r,
                                                                      const Cohesion& k) {
        if constexpr (kCombines<Cohesion, Law>) {
          for (std::size_t m = 0; m < batch.count; ++m) {
            Vec<D> displacement = batch.get(batch.displacement, m);
            Spin<D> spring = Rolling::kTorque ? batch.get_spin(batch.rolling_history, m) : Spin<D>{};
            double bond = batch.bond[m];
            const ContactResult<D> f =
                contact_force(l, t, r, k, batch.geometry(m), displacement, spring, bond, material, dt, counters, conventions);
            batch.set_result(m, f, displacement, spring, bond);
          }
        }
      },
      law, tangential, rolling, cohesion);
}

template void scalar_contact_batch(ContactBatch<2>&, const NormalLaw&, const TangentialModel&, const RollingModel&,
                                   const CohesionModel&, const MaterialPair&, const ContactConventions&, double,
                                   ContactCounters&);
template void scalar_contact_batch(ContactBatch<3>&, const NormalLaw&, const TangentialModel&, const RollingModel&,
                                   const CohesionModel&, const MaterialPair&, const ContactConventions&, double,
                                   ContactCounters&);

}  // namespace hopperdem
