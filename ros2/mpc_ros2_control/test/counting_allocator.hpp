// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// Counts the heap operations of the calling thread. The test binary interposes malloc, calloc,
// realloc, free, memalign, aligned_alloc and posix_memalign (counting_allocator.cpp), so every
// heap operation of the process goes through it: C++'s operator new, rclcpp's, and the Rust
// library's inside the plugin (Rust's system allocator calls malloc & co. through the dynamic
// linker; the plugin's --exclude-libs hides its own symbols, not the ones it imports).
// Only the counting thread is counted: the executor's and the realtime publisher's threads may
// allocate meanwhile, as they do inside a controller_manager, without touching the count.

#ifndef MPC_ROS2_CONTROL__TEST__COUNTING_ALLOCATOR_HPP_
#define MPC_ROS2_CONTROL__TEST__COUNTING_ALLOCATOR_HPP_

namespace mpc_test
{

struct HeapCounts
{
  long allocations = 0;
  long frees = 0;
};

/// Starts counting this thread's heap operations (from zero).
void start_counting();

/// Stops counting and returns what was counted since start_counting().
HeapCounts stop_counting();

}  // namespace mpc_test

#endif  // MPC_ROS2_CONTROL__TEST__COUNTING_ALLOCATOR_HPP_
