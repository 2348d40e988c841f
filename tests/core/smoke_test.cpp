#include <gtest/gtest.h>
#include "sim.hpp"
TEST(Smoke, Builds) { quadlab::Simulation sim(quadlab::SimConfig{}); EXPECT_EQ(sim.time(), 0); }
