//! A control period allocates nothing once the loop is built. A counting global allocator in
//! this test binary counts the current thread's allocations only.

use gendyn::allocation_count::{allocations_on_this_thread, CountingAllocator};
use gendyn_example_panda_loop::{HoldLoop, LoopSettings};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn a_control_period_does_not_allocate() {
    let mut control = HoldLoop::new(&LoopSettings::default()).unwrap();
    let before = allocations_on_this_thread();
    for _ in 0..200 {
        control.step().unwrap();
    }
    assert_eq!(allocations_on_this_thread() - before, 0);
}
