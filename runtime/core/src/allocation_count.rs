//! Proving a real-time path allocation-free: a global allocator that counts the allocations
//! of the calling thread.
//!
//! Install it in a test binary of its own (a global allocator is per binary) and compare
//! the count around the code under test. The count is per thread, so tests running in
//! parallel threads of one process do not disturb each other.
//!
//! ```
//! use gendyn_core::allocation_count::{allocations_on_this_thread, CountingAllocator};
//! use gendyn_core::nalgebra::Matrix3;
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! let before = allocations_on_this_thread();
//! let m = Matrix3::new(2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0);
//! let inverse = m.try_inverse();                     // fixed-size: on the stack
//! assert_eq!(allocations_on_this_thread(), before);
//! let heap = vec![inverse; 4];                       // a Vec allocates once
//! assert_eq!(allocations_on_this_thread(), before + 1);
//! # drop(heap);
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting each `alloc` and `realloc` of the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`; the count is a const-initialised
// thread-local `Cell` (no allocation, no destructor), so counting cannot recurse.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

fn count() {
    // `try_with`: during thread teardown the slot may be gone; such allocations are not ours.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// Allocations (and reallocations) the calling thread has made so far through
/// [`CountingAllocator`]; always 0 when it is not the global allocator.
pub fn allocations_on_this_thread() -> usize {
    ALLOCATIONS.with(Cell::get)
}
