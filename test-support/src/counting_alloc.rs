//! A global allocator that counts allocations, for the tests proving that
//! a hot path allocates nothing.
//!
//! [`Counting`] forwards every request to [`System`] and adds one to a
//! process-wide atomic counter for every allocation: `alloc`,
//! `alloc_zeroed` and `realloc` count one each (a `realloc` hands out a
//! new block, possibly moved), `dealloc` counts nothing. The counter lives
//! in this crate and only moves when the test binary declares `Counting`
//! as its global allocator (a global allocator must be declared by the
//! binary itself):
//!
//! ```rust,standalone_crate
//! #[global_allocator]
//! static A: test_support::Counting = test_support::Counting;
//!
//! fn main() {
//!     let n = test_support::allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
//!     assert!(n >= 1);
//!     assert_eq!(test_support::allocations_in(|| ()), 0);
//! }
//! ```
//!
//! Two counts are kept: one for the whole process ([`allocations`]) and
//! one per thread, which is what [`allocations_in`] reads: the allocations
//! of the calling thread while `f` runs. The test harness's own threads
//! allocate at times of their own (its main thread, waiting on the test's
//! result, allocates when a loaded machine wakes it), which a process-wide
//! count would blame on the code under test; the hot paths it checks run
//! on the calling thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The counting global allocator: [`System`] plus a count of allocations
/// (see the [module](self) documentation for what counts).
#[derive(Debug, Clone, Copy, Default)]
pub struct Counting;

/// Allocations since the start of the process (or the last [`reset`]).
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Allocations of this thread since it started (const-initialised and
    /// without a destructor: reachable from the allocator at any time,
    /// without allocating).
    static MINE: Cell<usize> = const { Cell::new(0) };
}

/// Counts one allocation, in the process and in this thread.
fn count() {
    ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    let _ = MINE.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards its arguments unchanged to `System`, which
// upholds the `GlobalAlloc` contract; the counting is an atomic add that
// neither allocates nor unwinds.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's guarantees for `layout` are `System.alloc`'s
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as for `alloc`
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: `ptr` was allocated by this allocator, that is by `System`,
        // with `layout`; the caller's guarantees are `System.realloc`'s
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator, that is by `System`,
        // with `layout`
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// The number of allocations counted so far (since the start of the
/// process or the last [`reset`]); zero forever unless the binary declares
/// [`Counting`] as its global allocator.
pub fn allocations() -> usize {
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Sets the count back to zero.
pub fn reset() {
    ALLOCATIONS.store(0, Ordering::SeqCst);
}

/// Runs `f` and returns the number of allocations this thread made while
/// it ran (the difference of two reads of the thread's count, so it does
/// not disturb a count kept around it).
pub fn allocations_in(f: impl FnOnce()) -> usize {
    let mine = || MINE.try_with(Cell::get).unwrap_or(0);
    let before = mine();
    f();
    mine() - before
}
