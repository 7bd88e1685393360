#pragma once
// How a stress-controlled stage equilibrates (a scene's `method`) and so how the engine steps (Relaxation).

namespace gs {

// Damped: velocity Verlet with the contact dashpots; Cundall: the same steps with Cundall's local damping in
// place of the dashpots; Fire: FIRE relaxation (fire.hpp).
enum class RelaxationMethod { Damped, Cundall, Fire };

}  // namespace gs
