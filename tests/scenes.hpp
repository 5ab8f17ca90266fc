#pragma once
// Scenes shared by the tests (and later the benchmarks): small, fully specified settings.
#include "hopperdem/sim/settings.hpp"

namespace hopperdem::scenes {

// A box with no gravity, no damping and no friction unless the test asks for them.
inline Settings quiet_box(int dimension, NormalLaw law = HookeLaw{500.0}) {
  Settings s;
  s.dimension = dimension;
  s.container = ContainerKind::box;
  s.box = {40.0, 40.0, 40.0};
  s.law = law;
  s.particle_pair = {0.0, 0.73, 0.0, 0.0};
  s.wall_pair = {0.0, 0.37, 0.0, 0.0};
  s.gravity.assign(dimension, 0.0);
  s.fill.method = FillMethod::none;  // the test adds the particles
  s.count = 0;
  s.open = 1e9;
  s.stop = 2e9;
  s.polydispersity = 0.0;
  return s;
}

// The paper's hopper, made small enough for a test.
inline Settings small_hopper(int dimension) {
  Settings s;
  s.dimension = dimension;
  s.container = ContainerKind::hopper;
  if (dimension == 2) {
    s.hopper = {12.0, 6.0, 90.0, 30.0};
    s.count = 120;
    s.fill.rate = 30;
    s.fill.initial_speed = 3;
    s.fill.thickness = 3;
    s.fill.interval = 0.5;
    s.open = 8.0;
    s.stop = 16.0;
  } else {
    s.hopper = {8.0, 5.0, 90.0, 20.0};
    s.count = 300;
    s.fill.rate = 150;
    s.open = 6.0;
    s.stop = 18.0;
  }
  return s;
}

}  // namespace hopperdem::scenes
