// The tests' main(): the same process settings as the executables
// (core/runtime.h), then every test.
#include <gtest/gtest.h>

#include "core/base/runtime.h"

int main(int argc, char** argv) {
  higs::use_passive_thread_waits(argv);
  higs::configure_allocator();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
