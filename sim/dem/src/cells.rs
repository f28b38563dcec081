//! Arrays shared by the threads of one force pass ([`super::engine`]'s blocks in segments), where
//! a schedule, not the borrow checker, keeps any element from being read by one thread while
//! another writes it: each thread writes only its own blocks, and reads another's grains only
//! while that thread leaves them alone (see `Engine::compute_forces_knowing`).

use std::marker::PhantomData;

/// A mutable slice handed to several threads at once.
#[derive(Clone, Copy)]
pub(super) struct Cells<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// The elements move between threads only as the schedule allows (the module's text).
unsafe impl<T: Send> Send for Cells<'_, T> {}
unsafe impl<T: Send> Sync for Cells<'_, T> {}

impl<'a, T: Copy> Cells<'a, T> {
    pub fn new(slice: &'a mut [T]) -> Cells<'a, T> {
        Cells { ptr: slice.as_mut_ptr(), len: slice.len(), _borrow: PhantomData }
    }

    /// Element `i` (bounds checked); no thread may be writing it.
    #[inline(always)]
    pub fn get(&self, i: usize) -> T {
        assert!(i < self.len, "index {i} out of {}", self.len);
        // SAFETY: in bounds; the schedule keeps writers of element i away while it is read.
        unsafe { self.ptr.add(i).read() }
    }

    /// Elements `lo..hi` to write.
    ///
    /// # Safety
    /// No other thread may read or write `lo..hi` while the slice lives, and this thread only
    /// through it.
    #[inline]
    pub unsafe fn part(&self, lo: usize, hi: usize) -> &'a mut [T] {
        assert!(lo <= hi && hi <= self.len, "part {lo}..{hi} of {}", self.len);
        // SAFETY: in bounds; exclusive by the caller's promise.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(lo), hi - lo) }
    }
}
