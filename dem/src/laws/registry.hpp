// The contact laws, by the name dem.contact.model takes. Adding a law is its
// header in laws/ (the interface of linear_spring.hpp: kName, History,
// kUsesRstar, roll, from(), force<kRoll>(), normal_energy(), history_energy(),
// add_stiffness_limits()) and one line in ContactLaws below; its parameters
// are keys of dem::ContactLaw's field table (scene.cpp). The engine compiles
// its force kernel once per law and picks one per step: no virtual call per
// contact.
#pragma once

#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "hertz_mindlin.hpp"
#include "linear_spring.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem::laws {

/// The registry: ContactModel k is the k-th law of this list.
using ContactLaws = std::tuple<LinearSpring, HertzMindlin>;

namespace detail {
template <class Tuple>
struct PairsOf;
template <class... L>
struct PairsOf<std::tuple<L...>> {
  using type = std::variant<std::pair<L, L>...>;
};
template <std::size_t K = 0, class Pair>
void make_pair_at(std::size_t index, const ContactLaw& c, const ContactLaw& w, Pair& out) {
  if constexpr (K < std::tuple_size_v<ContactLaws>) {
    using L = std::tuple_element_t<K, ContactLaws>;
    if (index == K)
      out = std::pair<L, L>{L::from(c, false), L::from(w, true)};
    else
      make_pair_at<K + 1>(index, c, w, out);
  }
}
}  // namespace detail

/// The bead-bead and the bead-wall law of one model.
using LawPair = detail::PairsOf<ContactLaws>::type;

/// The laws of the model c.model (w: the wall contact's parameters).
inline LawPair make_laws(const ContactLaw& c, const ContactLaw& w) {
  LawPair p;
  detail::make_pair_at(static_cast<std::size_t>(c.model), c, w, p);
  return p;
}

/// Every model by its name, in registry order.
inline std::vector<std::pair<ContactModel, const char*>> model_names() {
  std::vector<std::pair<ContactModel, const char*>> n;
  std::apply(
      [&](auto... law) {
        (n.push_back({static_cast<ContactModel>(n.size()), decltype(law)::kName}), ...);
      },
      ContactLaws{});
  return n;
}

}  // namespace shearlab::dem::laws
